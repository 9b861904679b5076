"""The compiled kernels' CPU builds against each other: single-pair inference and label time.

    python benchmarks/kernel_builds.py [--robots lshape,iiwa14,panda] [--before SITE]
        [--rounds 3] [--quick] [--json]

The package ships each C kernel built for any CPU of its architecture (``baseline``) and,
on x86-64, for the x86-64-v3 (AVX2, FMA, F16C) and x86-64-v4 (AVX-512) levels, and loads
the best one the CPU runs (``sv_planning/_native.py``). This script runs every build this
CPU can run, each in a fresh process with ``SV_PLANNING_CPU`` set, and measures

- one pair through ``SVModel.predict`` (median over calls, each on a new pair, as a planner
  asks) for the ``fast`` and the paper-size ``default`` checkpoints of models/;
- milliseconds per label of ``SweptVolumeLabeler.counts`` (Δ = 0.025 m, N = 100, uniform
  pairs, best of 3);

each figure the best of ``--rounds`` rounds that take the builds in turn. The cells column
sums the labels' cube counts: it is the same in every build.

``--before SITE`` adds a row for another installation of the package (a folder holding its
``sv_planning``, e.g. an unpacked wheel of an earlier version built with ``-march=native``),
measured the same way on the same checkpoints and pairs.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LEVELS = ("baseline", "x86-64-v3", "x86-64-v4")


def _latency(fn, a, b) -> float:
    for i in range(min(50, len(a))):
        fn(a[i], b[i])
    times = []
    for i in range(len(a)):
        t0 = time.perf_counter()
        fn(a[i], b[i])
        times.append(time.perf_counter() - t0)
    times.sort()
    return times[len(times) // 2]


def worker(robots: list[str], quick: bool) -> dict:
    """Measure in this process (its build is fixed by the environment)."""
    import numpy as np
    import torch

    import sv_planning as sv
    from sv_planning.learn.checkpoint import SVModel

    torch.set_num_threads(1)
    out = {"sv_planning": str(Path(sv.__file__).parent)}
    if (Path(sv.__file__).parent / "_native.py").exists():
        from sv_planning._native import variant

        out["mlp_build"] = variant("sv_planning.learn._mlp")
        out["voxel_build"] = variant("sv_planning.sweep._voxel")
    else:  # an installation from before the CPU builds
        out["mlp_build"] = out["voxel_build"] = "as built"
    calls, pairs = (300, 20) if quick else (3000, 200)
    for name in robots:
        robot = sv.load_robot(name)
        rng = np.random.default_rng(0)
        span = robot.upper - robot.lower
        a = robot.lower + span * rng.random((calls, robot.dof))
        b = robot.lower + span * rng.random((calls, robot.dof))
        row = {}
        for variant_name in ("fast", "default"):
            model = SVModel.load(ROOT / "models" / name / variant_name)
            row[f"{variant_name}_us"] = 1e6 * _latency(model.predict, a, b)
        lab = sv.SweptVolumeLabeler(robot, resolution=0.025, steps=100)
        best = None
        for _ in range(3):
            t0 = time.perf_counter()
            cells = lab.counts(a[:pairs], b[:pairs])
            elapsed = (time.perf_counter() - t0) / pairs
            best = elapsed if best is None else min(best, elapsed)
        row["label_ms"] = 1e3 * best
        row["cells_sum"] = int(np.sum(cells))
        out[name] = row
    return out


def _run(robots, quick, env_extra) -> dict:
    env = dict(os.environ, OMP_NUM_THREADS="1", MKL_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    env.update(env_extra)
    cmd = [sys.executable, __file__, "--worker", "--robots", ",".join(robots)]
    cmd += ["--quick"] if quick else []
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=ROOT)
    if proc.returncode != 0:
        raise SystemExit(f"worker failed ({env_extra}):\n{proc.stderr[-3000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", default="lshape,iiwa14,panda")
    parser.add_argument("--before", help="a folder holding another build's sv_planning package")
    parser.add_argument("--quick", action="store_true", help="a smoke run: few calls and labels")
    parser.add_argument("--rounds", type=int, default=3, help="interleaved rounds, best kept (3)")
    parser.add_argument("--json", action="store_true", help="print one JSON object last")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    robots = args.robots.split(",")
    if args.worker:
        print(json.dumps(worker(robots, args.quick)))
        return

    from sv_planning._native import kernel

    cpu = int(kernel("sv_planning.learn._mlp").cpu_level())
    builds = {}
    if args.before:
        site = str(Path(args.before).resolve())
        builds["before"] = {"PYTHONPATH": site}
    for level, need in zip(LEVELS, (0, 3, 4)):
        if cpu >= need:
            builds[level] = {"SV_PLANNING_CPU": level}
    # rounds interleaved, the best of them per figure: what another process on the machine
    # costs one round does not decide the comparison
    rounds: dict[str, list[dict]] = {b: [] for b in builds}
    for _ in range(args.rounds):
        for build, env in builds.items():
            res = _run(robots, args.quick, env)
            if build == "before" and not res["sv_planning"].startswith(site):
                raise SystemExit(f"--before {site}: the worker imported {res['sv_planning']}")
            rounds[build].append(res)
    runs = {}
    for build, results in rounds.items():
        best = dict(results[0])
        for name in robots:
            best[name] = {key: min(r[name][key] for r in results) for key in results[0][name]}
        runs[build] = best

    print(
        f"x86-64 level of this CPU: {cpu}; one thread; medians over new pairs, "
        f"best of {args.rounds} interleaved rounds"
    )
    print(f"{'build':<11} {'robot':<7} {'fast µs':>8} {'default µs':>11} {'ms / label':>11}  cells")
    for build, res in runs.items():
        for name in robots:
            r = res[name]
            print(
                f"{build:<11} {name:<7} {r['fast_us']:8.1f} {r['default_us']:11.1f} "
                f"{r['label_ms']:11.2f}  {r['cells_sum']}"
            )
    if args.json:
        print(json.dumps({"cpu_level": cpu, "runs": runs}))


if __name__ == "__main__":
    main()
