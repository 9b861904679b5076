"""One build's figures for ``benchmarks.system.kernel_builds``, in a process of its own.

    python benchmarks/system/kernel_worker.py [--robots lshape,iiwa14,panda] [--quick]

``kernel_builds`` starts it once per build and round, with ``SV_PLANNING_CPU`` set (or, for
``--before``, ``PYTHONPATH``), one thread each, and reads the one JSON object it prints. It
is run as a file and imports nothing of ``benchmarks``: the folder it stands in holds no
``sv_planning``, so the environment alone decides which installation and build it measures.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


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


def measure(robots: list[str], quick: bool) -> dict:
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", default="lshape,iiwa14,panda")
    parser.add_argument("--quick", action="store_true", help="a smoke run: few calls and labels")
    args = parser.parse_args()
    print(json.dumps(measure(args.robots.split(","), args.quick)))


if __name__ == "__main__":
    main()
