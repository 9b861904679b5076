"""Overhead of our Python planners against OMPL's C++ planners on the same problems.

    python -m benchmarks.planning.planner_overhead [--robots panda,iiwa14] [--seeds 5] [--time 10]
        [--quick] [--json]

For each robot and generated scene (table, shelf, box, cage), each seed gives one problem
(seeded start and goal). On it run OMPL's C++ RRT-Connect and PRM, and our RRT-Connect and
PRM with Euclidean distance, all with the same Python validity checker, and our
RRT-Connect with the pretrained SV′ metric (models/ROBOT/fast). Reported: runs solved, the
median time to solution, the median collision checks, time per collision check, and for
SV the share of time spent in the metric. Times depend on the machine: compare rows of one
run only.
"""

from __future__ import annotations

import time

import numpy as np
from ompl import geometric as og
from ompl import util as ou

from benchmarks.common import argument_parser, print_json
from sv_planning import load_robot
from sv_planning.learn.checkpoint import CheckpointError, load_pretrained
from sv_planning.planning import (
    EuclideanDistance,
    SVDistance,
    generate_problem,
    make_setup,
    register_metric,
)


def run_one(robot, problem, kind, seed, limit, sv_model):
    ou.RNG.setSeed(seed + 1)
    ss = make_setup(robot, problem)
    planner = None
    if kind == "ompl-rrtconnect":
        ss.setPlanner(og.RRTConnect(ss.getSpaceInformation()))
    elif kind == "ompl-prm":
        ss.setPlanner(og.PRM(ss.getSpaceInformation()))
    else:
        name, metric = kind.split("-")[1], kind.split("-")[2]
        m = EuclideanDistance(robot) if metric == "euclidean" else SVDistance(sv_model, robot)
        planner = register_metric(ss, m, name)
    checker = ss.getStateValidityChecker()
    t0 = time.perf_counter()
    ss.solve(limit)
    dt = time.perf_counter() - t0
    checks = int(getattr(getattr(checker, "checker", checker), "checks", 0))
    out = {"seconds": dt, "solved": bool(ss.haveExactSolutionPath()), "checks": checks}
    if planner is not None:
        c = planner.counters
        out["metric_seconds"] = c["metric_seconds"]
        out["metric_calls"] = c["metric_calls"]
    return out


def main():
    p = argument_parser(__doc__, quick="a smoke run")
    p.add_argument("--robots", default="panda,iiwa14")
    p.add_argument("--scenes", default="table,shelf,box,cage")
    p.add_argument("--seeds", type=int, default=5)
    p.add_argument("--time", type=float, default=10.0)
    args = p.parse_args()
    ou.setLogLevel(ou.LOG_NONE)
    seeds = 2 if args.quick else args.seeds
    scenes = args.scenes.split(",")[:2] if args.quick else args.scenes.split(",")
    kinds = [
        "ompl-rrtconnect",
        "ours-rrtconnect-euclidean",
        "ours-rrtconnect-sv",
        "ompl-prm",
        "ours-prm-euclidean",
    ]
    report = {}
    for rname in args.robots.split(","):
        robot = load_robot(rname)
        try:
            sv_model = load_pretrained(rname, "fast")
        except CheckpointError:
            sv_model = None
        for scene in scenes:
            rows = {k: [] for k in kinds if sv_model is not None or not k.endswith("-sv")}
            for seed in range(seeds):
                problem = generate_problem(robot, scene, seed=seed)
                for kind in rows:
                    rows[kind].append(run_one(robot, problem, kind, seed, args.time, sv_model))
            report[f"{rname}/{scene}"] = rows
    print(f"planner overhead, {seeds} seeds per scene, {args.time} s limit")
    print(
        f"{'problem':14} {'planner':26} {'solved':>7} {'median s':>9} {'checks':>7} "
        f"{'µs/check':>9} {'metric %':>9}"
    )
    summary = {}
    for key, rows in report.items():
        for kind, runs in rows.items():
            solved = [r for r in runs if r["solved"]]
            med = float(np.median([r["seconds"] for r in solved])) if solved else float("nan")
            checks = float(np.median([r["checks"] for r in runs]))
            per = np.median([r["seconds"] / max(r["checks"], 1) for r in runs]) * 1e6
            share = (
                np.median([r["metric_seconds"] / r["seconds"] for r in runs]) * 100
                if "metric_seconds" in runs[0]
                else float("nan")
            )
            summary.setdefault(key, {})[kind] = {
                "solved": len(solved),
                "runs": len(runs),
                "median_seconds": med,
                "median_checks": checks,
                "us_per_check": per,
                "metric_share": share,
            }
            print(
                f"{key:14} {kind:26} {len(solved):3d}/{len(runs):<3d} {med:9.4f} "
                f"{checks:7.0f} {per:9.1f} {share:9.1f}"
            )
    print_json(args, summary)


if __name__ == "__main__":
    main()
