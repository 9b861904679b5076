"""Two benchmark folders of the same problems side by side: before and after a change.

    python -m benchmarks.planning.compare_runs BEFORE AFTER [--robots panda,iiwa14] [--json]

BEFORE and AFTER are ``sv-planning benchmark --out`` folders (``OUT/ROBOT/ROBOT.db``, one per
robot) of the same command, run on two versions of the code (docs/collision.md runs it on
the commit before the broad-phase collision check and on the one after). Per robot and
planner: runs solved before and after, the median time to solution over the problems both
solved, the geometric mean of the after/before time ratio there, and collision checks per
solved run; then, for each robot, SV′'s time against Euclidean distance's (geometric mean
over the problems both metrics solved) before and after, for the planner given by
``--planner`` (the backing-off RRT-Connect by default). ``--json`` prints the rows as one
JSON object on the last line.
"""

from __future__ import annotations

import sqlite3
from pathlib import Path

import numpy as np

from benchmarks.common import argument_parser, print_json

QUERY = """select e.name, p.name, r.solved, r.time, r.collision_checks from runs r
           join experiments e on e.id = r.experimentid
           join plannerConfigs p on p.id = r.plannerid"""


def read(folder: Path, robot: str) -> dict:
    """{planner: {problem: (solved, time, checks)}} of one robot's database."""
    db = folder / robot / f"{robot}.db"
    if not db.is_file():
        raise SystemExit(f"compare_runs: no {db}")
    out: dict = {}
    with sqlite3.connect(db) as con:
        for problem, planner, solved, t, checks in con.execute(QUERY):
            out.setdefault(planner.removeprefix("geometric_"), {})[problem] = (solved, t, checks)
    return out


def _gmean(ratios) -> float:
    return float(np.exp(np.mean(np.log(ratios)))) if len(ratios) else float("nan")


def compare(before: dict, after: dict) -> list[dict]:
    rows = []
    for planner in sorted(set(before) & set(after)):
        b, a = before[planner], after[planner]
        both = [p for p in b if p in a and b[p][0] and a[p][0]]
        checks = [[v[2] for v in side.values() if v[0] and v[2] is not None] for side in (b, a)]
        rows.append({
            "planner": planner,
            "problems": len(set(b) | set(a)),
            "solved": [sum(v[0] for v in b.values()), sum(v[0] for v in a.values())],
            "both": len(both),
            "median_time": [float(np.median([s[p][1] for p in both])) if both else None
                            for s in (b, a)],
            "time_ratio": _gmean([a[p][1] / b[p][1] for p in both]),
            "checks_per_solved": [float(np.mean(c)) if c else None for c in checks],
        })  # fmt: skip
    return rows


def metric_ratio(runs: dict, planner: str) -> tuple[float, int]:
    """SV′ (prefiltered) time over Euclidean distance's, on the problems both solved."""
    sv, eu = runs.get(f"{planner}[prefilter]", {}), runs.get(f"{planner}[euclidean]", {})
    both = [p for p in sv if p in eu and sv[p][0] and eu[p][0]]
    return _gmean([sv[p][1] / eu[p][1] for p in both]), len(both)


def main() -> None:
    p = argument_parser(__doc__)
    p.add_argument("before", type=Path)
    p.add_argument("after", type=Path)
    p.add_argument("--robots", default="panda,iiwa14")
    p.add_argument("--planner", default="RRTConnectBackoff")
    args = p.parse_args()
    report: dict = {}
    print("| robot | planner | solved before / after | median time to solution, s: before / "
          "after (problems both solved) | time after / before | checks per solved run "
          "before / after |")  # fmt: skip
    print("|---|---|---|---|---|---|")
    for robot in args.robots.split(","):
        before, after = read(args.before, robot), read(args.after, robot)
        rows = compare(before, after)
        ratios = [metric_ratio(before, args.planner), metric_ratio(after, args.planner)]
        report[robot] = {"rows": rows, "metric_ratio": ratios}
        for r in rows:
            t = r["median_time"]
            times = f"{t[0]:.3f} / {t[1]:.3f}" if r["both"] else "– / –"
            c = r["checks_per_solved"]
            checks = f"{c[0]:.0f} / {c[1]:.0f}" if None not in c else "–"
            solved = f"{r['solved'][0]} / {r['solved'][1]} of {r['problems']}"
            print(f"| {robot} | {r['planner']} | {solved} | {times} ({r['both']}) "
                  f"| {r['time_ratio']:.2f}× | {checks} |")  # fmt: skip
    print()
    print(f"| robot | SV′ prefiltered / Euclidean time, {args.planner}: before | after |")
    print("|---|---|---|")
    for robot, rep in report.items():
        (rb, nb), (ra, na) = rep["metric_ratio"]
        print(f"| {robot} | {rb:.2f}× ({nb}) | {ra:.2f}× ({na}) |")
    print_json(args, report)


if __name__ == "__main__":
    main()
