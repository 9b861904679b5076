"""The planning comparison of docs/results.md: SV′ against Euclidean distance, three robots.

    python benchmarks/planning_comparison.py [--problems 5] [--runs 2] [--time 5]
        [--out bench/comparison] [--robots lshape,panda,iiwa14] [--quick] [--json]

Runs ``sv-planning benchmark`` (``run_benchmark``) for each robot on its three scenes:
the L-shape in ``window``, ``windows`` and ``room``; each arm in the pick problems
``bookshelf``, ``box_pick`` and ``table_under_pick``. Each scene gives ``--problems``
seeded problems and each planner runs ``--runs`` times on each, so a cell pools
problems x runs attempts. Our PRM, RRT and RRT-Connect run with the small pretrained SV′
network and with Euclidean distance, beside OMPL's C++ PRM and RRT-Connect. Per robot the
output folder holds the OMPL logs, a Planner Arena database and two PNGs (time box plots,
success over time).

The table gives, per scene and planner, the share of attempts solved, and collision checks
per solved attempt, for each metric; ``--json`` prints every summary row as one JSON
object on the last line. ``--quick``: one problem, one run, 1 s, one scene per robot.
``--metrics`` picks the metrics (``prefilter``: SV′ on the candidates a weighted
Euclidean pass keeps), ``--no-reference`` leaves out OMPL's planners, and ``--also DIR``
adds the databases of an earlier run (same layout) to the table, so a second run with other
metrics joins the first.
"""

from __future__ import annotations

import argparse
import json
import time
from importlib.metadata import version
from pathlib import Path

from sv_planning.benchmarking import machine, plot, plot_success, run_benchmark, summary

SCENES = {
    "lshape": ["window", "windows", "room"],
    "panda": ["bookshelf", "box_pick", "table_under_pick"],
    "iiwa14": ["bookshelf", "box_pick", "table_under_pick"],
}


def _cell(row: dict | None) -> str:
    if row is None:
        return "-"
    share = f"{row['solved']}/{row['runs']}"
    checks = row.get("checks_per_solved")
    return share + (", " + f"{checks:,.0f}".replace(",", " ") if checks is not None else "")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robots", default="lshape,panda,iiwa14")
    p.add_argument("--problems", type=int, default=5)
    p.add_argument("--runs", type=int, default=2)
    p.add_argument("--time", type=float, default=5.0)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="bench/comparison")
    p.add_argument("--metrics", default="sv,euclidean")
    p.add_argument("--no-reference", action="store_true")
    p.add_argument("--also", nargs="*", default=[], help="output folders of earlier runs")
    p.add_argument("--quick", action="store_true")
    p.add_argument("--json", action="store_true")
    args = p.parse_args()
    if args.quick:
        args.problems, args.runs, args.time = 1, 1, 1.0
    rows = []
    started = time.perf_counter()
    for robot in args.robots.split(","):
        scenes = SCENES[robot][:1] if args.quick else SCENES[robot]
        out = Path(args.out) / robot
        db = run_benchmark(
            robot, scenes, ["prm", "rrt", "rrtconnect"], args.metrics.split(","), args.time,
            args.runs, out, seed=args.seed, problems=args.problems,
            reference=not args.no_reference,
        )  # fmt: skip
        plot(db, out / f"{robot}_time.png")
        plot_success(db, out / f"{robot}_success.png")
        rows += [{"robot": robot, **r} for r in summary(db)]
        for folder in args.also:
            earlier = Path(folder) / robot / f"{robot}.db"
            if earlier.is_file():
                rows += [{"robot": robot, **r} for r in summary(earlier)]
    print(
        f"\n{args.problems} problems per scene (seeds {args.seed}..), {args.runs} runs each, "
        f"{args.time} s per run; {machine()}, OMPL {version('ompl')}; "
        f"{time.perf_counter() - started:.0f} s in all"
    )
    print("solved / attempts, collision checks per solved attempt\n")
    index = {(r["robot"], r["scene"], r["planner"]): r for r in rows}
    metrics = [m for m in ("sv", "prefilter", "euclidean") if any(f"[{m}]" in k[2] for k in index)]
    names = {"sv": "SV′", "prefilter": "SV′ prefiltered", "euclidean": "Euclidean"}
    head = "| robot | scene | planner | " + " | ".join(names[m] for m in metrics)
    print(head + " | OMPL C++ (Euclidean) |\n|" + "---|" * (4 + len(metrics)))
    for robot, scene in sorted({(r["robot"], r["scene"]) for r in rows}):
        for planner in ("PRM", "RRT", "RRTConnect"):
            cells = [_cell(index.get((robot, scene, f"{planner}[{m}]"))) for m in metrics]
            cells.append(_cell(index.get((robot, scene, planner))))
            print(f"| {robot} | {scene} | {planner} | " + " | ".join(cells) + " |")
    if args.json:
        print(json.dumps({"settings": vars(args), "summary": rows}))


if __name__ == "__main__":
    main()
