"""The compiled kernels' CPU builds against each other: single-pair inference and label time.

    python -m benchmarks.system.kernel_builds [--robots lshape,iiwa14,panda] [--before SITE]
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

import json
import os
import subprocess
import sys
from pathlib import Path

from benchmarks.common import argument_parser, print_json

ROOT = Path(__file__).resolve().parents[2]
#: Measures one build in a process of its own. It runs as a file, not as a module of the
#: checkout: its folder holds no ``sv_planning``, so the environment (``--before``'s
#: ``PYTHONPATH``) alone decides which installation it imports.
WORKER = Path(__file__).with_name("kernel_worker.py")
LEVELS = ("baseline", "x86-64-v3", "x86-64-v4")


def _run(robots, quick, env_extra) -> dict:
    env = dict(os.environ, OMP_NUM_THREADS="1", MKL_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    env.update(env_extra)
    cmd = [sys.executable, str(WORKER), "--robots", ",".join(robots)]
    cmd += ["--quick"] if quick else []
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=ROOT)
    if proc.returncode != 0:
        raise SystemExit(f"worker failed ({env_extra}):\n{proc.stderr[-3000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argument_parser(__doc__, quick="a smoke run: few calls and labels")
    parser.add_argument("--robots", default="lshape,iiwa14,panda")
    parser.add_argument("--before", help="a folder holding another build's sv_planning package")
    parser.add_argument("--rounds", type=int, default=3, help="interleaved rounds, best kept (3)")
    args = parser.parse_args()
    robots = args.robots.split(",")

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
    print_json(args, {"cpu_level": cpu, "runs": runs})


if __name__ == "__main__":
    main()
