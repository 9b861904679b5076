"""Labeling speed: seconds per swept-volume label, and how it grows with 1/Δ and with N.

    python -m benchmarks.labeling.speed [--pairs 200] [--quick] [--json] [--device cpu|cuda]

Pairs are uniformly random within each robot's bounds (seeded). The process is pinned to
one CPU core and numpy to one thread, so the figures are single-core. For each robot the
table gives the time per label at the paper's settings (Δ = 0.025 m, N = 100), split into
forward kinematics and placement in numpy ("place") and the C rasteriser ("kernel"), the
cubes occupied and the cube runs written per label (the work no voxel labeler of this
resolution can skip: each pose's own cubes must be visited), and the speed-up over the
paper's labeler (0.46 s for the rigid body, 4.06 s for the arm).

With ``--device``, the labeler's torch backend labels ``--torch-pairs`` pairs (the C path's
pairs first, then more from another seed) on that device, in batches, after a warm-up; the
table gives its labels per second next to the C kernel's, and checks that its cube counts
on the C path's pairs are identical. On the CPU it runs on the same single core, one
thread.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import platform  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

import sv_planning as sv  # noqa: E402
from benchmarks.common import argument_parser, print_json  # noqa: E402
from sv_planning.benchmarking import machine  # noqa: E402
from sv_planning.sweep.labeler import _voxel  # noqa: E402

PAPER_SECONDS = {"lshape": 0.46, "iiwa14": 4.06, "panda": 4.06}
TARGET_SECONDS = {"lshape": 4.6e-3, "iiwa14": 40e-3, "panda": 40e-3}


def _time_labels(labeler, q1, q2, repeats=3):
    """Best-of-`repeats` seconds per label, split into placement and kernel."""
    best = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        place = labeler._motion_placements(q1, q2, labeler.steps)
        t1 = time.perf_counter()
        cells = np.empty(len(q1), dtype=np.int64)
        touched = np.empty(len(q1), dtype=np.int64)
        _voxel.sweep_counts(
            labeler.parts.buffers,
            place,
            len(q1),
            labeler.steps + 1,
            labeler.resolution,
            cells,
            touched,
        )
        t2 = time.perf_counter()
        run = ((t1 - t0) / len(q1), (t2 - t1) / len(q1))
        if best is None or sum(run) < sum(best):
            best = run
    return best, cells, touched


def _time_torch(robot, device, q1, q2, batch_memory):
    """Labels per second of the torch backend (best of two runs after a warm-up), counts."""
    import torch

    lab = sv.SweptVolumeLabeler(
        robot, resolution=0.025, steps=100, device=device, batch_memory=batch_memory
    )
    lab.counts(q1[:4], q2[:4])  # warm-up: CUDA context, kernels, allocator
    if lab.device.type == "cuda":
        torch.cuda.reset_peak_memory_stats(lab.device)
    best, cells = None, None
    for _ in range(2):
        t0 = time.perf_counter()
        cells = lab.counts(q1, q2)  # back on the host: the device has finished
        elapsed = time.perf_counter() - t0
        best = elapsed if best is None else min(best, elapsed)
    info = {
        "device": str(lab.device),
        "pairs": len(q1),
        "labels_per_second": len(q1) / best,
        "seconds_per_label": best / len(q1),
        "batch_memory_bytes": lab._torch.memory,
    }
    if lab.device.type == "cuda":
        info["device_name"] = torch.cuda.get_device_name(lab.device)
        info["peak_memory_bytes"] = torch.cuda.max_memory_allocated(lab.device)
    else:
        info["threads"] = torch.get_num_threads()
    return info, cells


def _slope(xs, ys):
    return float(np.polyfit(np.log(xs), np.log(ys), 1)[0])


def main():
    parser = argument_parser(__doc__, quick="a smoke run: few pairs, small sweeps")
    parser.add_argument("--pairs", type=int, default=200, help="pairs per robot at Δ=0.025, N=100")
    parser.add_argument("--robots", default="lshape,iiwa14,panda")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--device", choices=["cpu", "cuda"], help="also time the torch backend on this device"
    )
    parser.add_argument(
        "--torch-pairs",
        type=int,
        help="pairs per robot for the torch backend (default: --pairs on cpu, 4000 on cuda)",
    )
    parser.add_argument(
        "--batch-memory", type=int, help="torch backend scratch budget, MiB (its default)"
    )
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    if args.device:
        import torch

        torch.set_num_threads(1)  # the process has one core
    pairs = 10 if args.quick else args.pairs
    scan_pairs = 5 if args.quick else max(20, args.pairs // 5)
    deltas = (0.05, 0.025) if args.quick else (0.05, 0.025, 0.0125)
    steps_list = (25, 100) if args.quick else (25, 50, 100, 200)
    torch_pairs = args.torch_pairs or (
        (40 if args.quick else 4000) if args.device == "cuda" else pairs
    )
    batch_memory = args.batch_memory << 20 if args.batch_memory else None

    report = {
        "machine": f"{machine()}, 1 used",
        "python": platform.python_version(),
        "pairs": pairs,
        "robots": {},
    }
    if args.device:
        import torch

        report["torch"] = torch.__version__
    rows = []
    for name in args.robots.split(","):
        robot = sv.load_robot(name)
        rng = np.random.default_rng(args.seed)
        q1, q2 = robot.sample_uniform(pairs, rng), robot.sample_uniform(pairs, rng)
        lab = sv.SweptVolumeLabeler(robot, resolution=0.025, steps=100)
        (place, kernel), cells, touched = _time_labels(lab, q1, q2)
        total = place + kernel
        by_delta = {}
        for d in deltas:
            lab_d = sv.SweptVolumeLabeler(robot, resolution=d, steps=100)
            (p, k), _, _ = _time_labels(lab_d, q1[:scan_pairs], q2[:scan_pairs], repeats=1)
            by_delta[d] = p + k
        by_steps = {}
        for n in steps_list:
            lab_n = sv.SweptVolumeLabeler(robot, resolution=0.025, steps=n)
            (p, k), _, _ = _time_labels(lab_n, q1[:scan_pairs], q2[:scan_pairs], repeats=1)
            by_steps[n] = p + k
        entry = {
            "seconds_per_label": total,
            "placement_seconds": place,
            "kernel_seconds": kernel,
            "cells_occupied": float(cells.mean()),
            "cells_touched": float(touched.mean()),
            "ns_per_cell_touched": kernel / touched.mean() * 1e9,
            "mean_sv_m3": float(cells.mean() * lab.cell_volume),
            "speedup_vs_paper": PAPER_SECONDS[name] / total,
            "target_seconds": TARGET_SECONDS[name],
            "seconds_by_resolution": {str(d): t for d, t in by_delta.items()},
            "exponent_inverse_resolution": _slope(
                [1 / d for d in by_delta], list(by_delta.values())
            ),
            "seconds_by_steps": {str(n): t for n, t in by_steps.items()},
            "exponent_steps": _slope(list(by_steps), list(by_steps.values())),
            "labels_per_second": 1 / total,
        }
        if args.device:
            extra = max(0, torch_pairs - pairs)
            more = np.random.default_rng(args.seed + 1)
            t1 = np.vstack([q1, robot.sample_uniform(extra, more)])[:torch_pairs]
            t2 = np.vstack([q2, robot.sample_uniform(extra, more)])[:torch_pairs]
            info, counts = _time_torch(robot, args.device, t1, t2, batch_memory)
            common = min(pairs, torch_pairs)
            info["identical_to_c"] = bool(np.array_equal(counts[:common], cells[:common]))
            info["compared_pairs"] = common
            info["speedup_vs_c"] = info["labels_per_second"] * total
            entry["torch"] = info
        report["robots"][name] = entry
        rows.append((name, entry))

    print(
        f"label speed, Δ = 0.025 m, N = 100, {pairs} uniform pairs per robot, one core "
        f"({report['machine']})"
    )
    print(
        f"{'robot':8} {'ms/label':>9} {'place ms':>9} {'kernel ms':>10} {'target ms':>10} "
        f"{'occupied':>9} {'touched':>9} {'ns/touch':>9} {'× paper':>8}"
    )
    for name, e in rows:
        print(
            f"{name:8} {e['seconds_per_label'] * 1e3:9.2f} {e['placement_seconds'] * 1e3:9.2f} "
            f"{e['kernel_seconds'] * 1e3:10.2f} {e['target_seconds'] * 1e3:10.1f} "
            f"{e['cells_occupied']:9.0f} {e['cells_touched']:9.0f} "
            f"{e['ns_per_cell_touched']:9.1f} {e['speedup_vs_paper']:8.0f}"
        )
    if args.device:
        first = rows[0][1]["torch"]
        where = first.get("device_name", f"{first['device']}, {first.get('threads')} thread")
        print(
            f"\ntorch backend on {where}, torch {report['torch']}, Δ = 0.025 m, N = 100, "
            f"{torch_pairs} uniform pairs per robot in batches of "
            f"{first['batch_memory_bytes'] >> 20} MiB"
        )
        print(f"{'robot':8} {'C labels/s':>11} {'torch labels/s':>15} {'× C':>6} {'identical':>10}")
        for name, e in rows:
            t = e["torch"]
            same = f"{t['identical_to_c']} ({t['compared_pairs']})"
            print(
                f"{name:8} {e['labels_per_second']:11.1f} {t['labels_per_second']:15.1f} "
                f"{t['speedup_vs_c']:6.2f} {same:>10}"
            )
    print(
        "\ngrowth: ms/label against Δ (N = 100) and against N (Δ = 0.025); exponent = log-log slope"
    )
    for name, e in rows:
        ds = "  ".join(f"Δ={d}: {t * 1e3:.2f}" for d, t in e["seconds_by_resolution"].items())
        ns = "  ".join(f"N={n}: {t * 1e3:.2f}" for n, t in e["seconds_by_steps"].items())
        print(f"{name:8} {ds}  (1/Δ exponent {e['exponent_inverse_resolution']:.2f})")
        print(f"{'':8} {ns}  (N exponent {e['exponent_steps']:.2f})")
    print_json(args, report)


if __name__ == "__main__":
    main()
