"""Planning benchmark throughput: one process against Dask workers, and the full job on paper.

    python -m benchmarks.planning.dask_throughput [--robot panda] [--problems 2] [--runs 1]
        [--time 5] [--workers 2] [--quick] [--json]

Runs the same benchmark (``run_benchmark``: the recommended configuration, Lazy PRM heaviest
edge first, RRT and the backing-off RRT-Connect with prefiltered SV′ from ``fast1`` and
with Euclidean distance, OMPL's C++ PRM and RRT-Connect beside them, the workspace
validator at 7 cm; ``--problems`` seeded problems of each of the robot's three pick scenes,
``--runs`` runs of at most ``--time`` s each) into fresh folders three ways: in this process
(one problem after another), with ``workers=N`` (a ``LocalCluster`` of N one-thread
processes started by the benchmark, its start-up included), and on a ``LocalCluster`` of N
workers that is already running (started and warmed up with one problem before the clock
starts, as a cluster would be). Each gives problems per minute; the runs of our planners
are the same runs every way (common random numbers), which the script checks by their
sampler seeds.

From the one-process figure it projects the full MotionBenchMaker-size job, ``--full``
problems (700: seven Panda sets of 100) x the same planner set x ``--full-runs`` (10) runs,
on W workers: the one-process time per problem and run, times problems x runs, divided by
W and by the parallel efficiency measured on the running cluster (its speed-up over one
process, over N, at most 1). That assumes the efficiency holds at W (one worker per core,
problems spread evenly: a task costs milliseconds against a problem's seconds) and that the
problems are as hard as these; the time every run would take at its whole limit is printed
beside it.

A time-limited run on a shared machine solves less and takes other times, and where other
jobs keep the cores busy, N processes get a larger share of them than one, so the speed-up
can pass N: the 1-minute load average is printed. Needs the ``dask`` extra:
``pip install 'sv-planning[dask]'``.
"""

from __future__ import annotations

import os
import platform
import sqlite3
import tempfile
import time
from dataclasses import replace
from pathlib import Path

from benchmarks.common import argument_parser, print_json
from sv_planning.benchmarking import BenchmarkSettings, machine, run_benchmark
from sv_planning.cli._common import RECOMMENDED

SCENES = {"panda": ["bookshelf", "box_pick", "table_under_pick"], "lshape": ["window"]}
PLANNERS = ["lazyprmheaviest", "rrt", "rrtconnectbackoff"]
METRICS = [RECOMMENDED["metric"], "euclidean"]
PROJECTED_WORKERS = (1, 2, 8, 16, 32, 64)


def _seeds(db: Path) -> dict:
    """{(problem, planner): [sampler seed of each run]} of our planners."""
    con = sqlite3.connect(db)
    query = (
        "select e.name, p.name, r.sampler_seed from runs r join experiments e on"
        " r.experimentid = e.id join plannerConfigs p on r.plannerid = p.id"
        " where p.name like '%]' order by r.id"
    )
    seeds: dict = {}
    for problem, planner, seed in con.execute(query):
        seeds.setdefault((problem, planner), []).append(seed)
    con.close()
    return seeds


def main():
    p = argument_parser(__doc__, quick="a smoke run: L-shape, 2 problems, 0.5 s")
    p.add_argument("--robot", default="panda", choices=sorted(SCENES))
    p.add_argument("--problems", type=int, default=2, help="problems per scene (2)")
    p.add_argument("--runs", type=int, default=1, help="runs per planner and problem (1)")
    p.add_argument("--time", type=float, default=5.0, help="seconds per run (5)")
    p.add_argument("--workers", type=int, default=2, help="workers of the parallel runs (2)")
    p.add_argument("--full", type=int, default=700, help="problems of the projected job")
    p.add_argument("--full-runs", type=int, default=10, help="runs of the projected job")
    args = p.parse_args()
    if args.quick:
        args.robot, args.problems, args.runs, args.time = "lshape", 2, 1, 0.5
    scenes = SCENES[args.robot]
    n = args.problems * len(scenes)
    configs = len(PLANNERS) * len(METRICS) + 2  # and OMPL's PRM and RRT-Connect
    settings = BenchmarkSettings(
        scenes=tuple(scenes), planners=tuple(PLANNERS), metrics=tuple(METRICS),
        time_limit=args.time, runs=args.runs, problems=args.problems,
        model=RECOMMENDED["model"], workspace_resolution=RECOMMENDED["workspace_resolution"],
    )  # fmt: skip
    seconds: dict[str, float] = {}
    loads = [os.getloadavg()[0]]
    w = args.workers
    names = ("1 process", f"workers={w} (start-up included)", f"running LocalCluster of {w}")
    from sv_planning._dask import local_cluster

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)

        def timed(name: str, out: Path, **backend) -> None:
            start = time.perf_counter()
            run = run_benchmark(args.robot, settings, out=out, progress=False, **backend)
            seconds[name] = time.perf_counter() - start
            loads.append(os.getloadavg()[0])
            assert len(run.logs) == n and not run.failed, (name, run.failed)

        timed(names[0], tmp / "serial")
        timed(names[1], tmp / "workers", workers=w)
        with local_cluster(w) as client:
            # a problem for each worker
            warm = replace(settings, scenes=tuple(scenes[:1]), problems=w, time_limit=0.1)
            run_benchmark(args.robot, warm, out=tmp / "warm", scheduler=client, progress=False)
            timed(names[2], tmp / "cluster", scheduler=client)
        reference = _seeds(tmp / "serial" / f"{args.robot}.db")
        for folder in ("workers", "cluster"):
            assert _seeds(tmp / folder / f"{args.robot}.db") == reference, folder

    per_minute = {k: n / t * 60 for k, t in seconds.items()}
    speedup = seconds[names[0]] / seconds[names[2]]
    efficiency = speedup / w
    used = min(efficiency, 1.0)  # a speed-up past N is other jobs' CPU share, not ours
    per_problem_run = seconds[names[0]] / (n * args.runs)  # s, one process
    full_serial = args.full * args.full_runs * per_problem_run
    bound = args.full * args.full_runs * configs * args.time
    projected = {
        str(k): full_serial / (k * (used if k > 1 else 1.0)) / 3600 for k in PROJECTED_WORKERS
    }
    report = {
        "machine": machine(),
        "python": platform.python_version(),
        "robot": args.robot,
        "scenes": scenes,
        "problems": n,
        "runs": args.runs,
        "time_limit": args.time,
        "planner_configurations": configs,
        "workers": w,
        "seconds": seconds,
        "problems_per_minute": per_minute,
        "speedup": speedup,
        "efficiency": efficiency,
        "efficiency_projected": used,
        "seconds_per_problem_and_run": per_problem_run,
        "full_job": {
            "problems": args.full,
            "runs": args.full_runs,
            "hours_on_workers": projected,
            "hours_bound_one_worker": bound / 3600,
        },  # fmt: skip
        "load_average_1min_max": max(loads),
    }
    print(
        f"planning benchmark throughput, {args.robot}: {n} problems ({', '.join(scenes)}) x "
        f"{configs} planner configurations x {args.runs} run(s) of at most {args.time:g} s "
        f"({report['machine']}; 1-min load average up to {max(loads):.1f})"
    )
    print(f"{'backend':40} {'seconds':>8} {'problems/min':>13}")
    for name, t in seconds.items():
        print(f"{name:40} {t:8.1f} {per_minute[name]:13.2f}")
    print(
        f"speed-up of the running cluster over one process: {speedup:.2f} "
        f"({100 * efficiency:.0f} % of {w})"
    )
    print(
        f"\nprojected: {args.full} problems x {configs} configurations x {args.full_runs} runs "
        f"({per_problem_run:.1f} s per problem and run in one process, parallel efficiency "
        f"{100 * used:.0f} %; {bound / 3600:.0f} h on one worker if every run used its whole "
        "limit)"
    )
    print(f"{'workers':>8} {'hours':>8}")
    for k, hours in projected.items():
        print(f"{k:>8} {hours:8.1f}")
    print_json(args, report)


if __name__ == "__main__":
    main()
