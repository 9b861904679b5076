"""The planning comparison of docs/results.md: SV′ against Euclidean distance, three robots.

    python benchmarks/planning_comparison.py [--problems 5] [--runs 2] [--time 5]
        [--out bench/comparison] [--robots lshape,panda,iiwa14] [--workspace-resolution M]
        [--quick] [--json]

Runs ``sv-planning benchmark`` for each robot, in a process of its own, on its three scenes:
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
adds the databases of earlier runs (same layout): cells of the same robot, scene and
planner are pooled, so a second run with other metrics or problems joins the first.
``--no-run`` only reports the ``--also`` folders. ``--workspace-resolution M`` checks
motions at states between which no point of the robot moves more than M metres, instead of
OMPL's C-space steps; ``--range R`` sets RRT's and RRT-Connect's longest step (a C-space
length, or ``N%`` of the maximum extent; OMPL's 20 % by default); ``--model`` names the
SV′ network (a pretrained variant such as ``fast1``, or a checkpoint folder; ``fast`` by
default). Databases checked by different validators, or run with different ranges or
networks, are not pooled.

A second table pools each robot's scenes: runs solved and collision checks per solved run
per planner and metric, and SV′'s checks against Euclidean distance's on the same
problems: over the problems that both solved (at least one run each), the geometric mean
of the ratio of their mean checks per solved run with a 95 % bootstrap interval (problems
resampled), and on how many of those problems SV′ needed fewer (and, in brackets, exactly
as many: with the benchmark's common random numbers, runs that no metric decision told
apart). Checks per solved run alone favour the metric that solves fewer hard problems.
Success is paired the same way: on how many problems SV′ solved a larger (+) or a smaller
(−) share of its runs than Euclidean distance, with the two-sided sign test's p of that
split. Runs of the same problem in different databases (``--also``) are pooled before
either comparison.
"""

from __future__ import annotations

import argparse
import json
import math
import sqlite3
import subprocess
import sys
import time
from importlib.metadata import version
from pathlib import Path

import numpy as np

from sv_planning.benchmarking import machine, summary

SCENES = {
    "lshape": ["window", "windows", "room"],
    "panda": ["bookshelf", "box_pick", "table_under_pick"],
    "iiwa14": ["bookshelf", "box_pick", "table_under_pick"],
}


PLANNERS = (
    "PRM", "PRMcomponents", "LazyPRM", "LazyPRMheaviest", "RRT", "RRTretry", "RRTConnect",
    "RRTConnectBackoff",
)  # fmt: skip


def _cell(row: dict | None) -> str:
    if row is None:
        return "-"
    share = f"{row['solved']}/{row['runs']}"
    checks = row.get("checks_per_solved")
    return share + (", " + f"{checks:,.0f}".replace(",", " ") if checks is not None else "")


def _pool(rows: list[dict]) -> dict:
    """Summary rows pooled per (robot, scene, planner): runs, solved, checks per solved."""
    cells: dict = {}
    for r in rows:
        c = cells.setdefault((r["robot"], r["scene"], r["planner"]), [0, 0, 0.0, False])
        c[0] += r["runs"]
        c[1] += r["solved"]
        if r.get("checks_per_solved") is not None:
            c[2] += r["checks_per_solved"] * r["solved"]
            c[3] = True
    return {
        k: {"runs": n, "solved": s, "checks_per_solved": checks / s if has and s else None}
        for k, (n, s, checks, has) in cells.items()
    }


def _problem_runs(db: Path) -> dict:
    """{(problem, planner): [(solved, collision checks), ...]} of one database's runs."""
    con = sqlite3.connect(str(db))
    runs: dict = {}
    query = (
        "select e.name, p.name, r.solved, r.collision_checks from runs r"
        " join experiments e on r.experimentid = e.id"
        " join plannerConfigs p on r.plannerid = p.id"
    )
    for problem, planner, solved, checks in con.execute(query):
        key = (problem, planner.removeprefix("geometric_"))
        runs.setdefault(key, []).append((bool(solved), checks))
    con.close()
    return runs


#: Experiment parameters that databases must share to be pooled: (value in databases made
#: before the parameter was recorded, how the report names it).
POOLED_ALIKE = {
    "motion_validator": ("C-space 0.005", "motions checked"),
    "tree_range": ("20%", "tree planners' range"),
    "sv_model": ("fast", "SV′ network"),
}


def _settings(db: Path, column: str) -> set[str]:
    """The values of an experiment parameter in a database (its default where not recorded)."""
    con = sqlite3.connect(str(db))
    columns = {r[1] for r in con.execute("pragma table_info(experiments)")}
    if column in columns:
        found = {r[0] for r in con.execute(f"select distinct {column} from experiments")}
    else:
        found = {POOLED_ALIKE[column][0]}
    con.close()
    return found


def _pairs(problems: dict, planner: str, metric: str):
    """(runs with ``metric``, runs with Euclidean distance) of each problem both ran."""
    for (problem, name), runs in problems.items():
        other = problems.get((problem, f"{planner}[euclidean]"))
        if name == f"{planner}[{metric}]" and other is not None:
            yield runs, other


def _paired(problems: dict, planner: str, metric: str) -> str:
    """``metric`` against Euclidean on the problems both solved: geometric mean, fewer/all.

    The brackets hold a 95 % bootstrap interval of the geometric mean (problems resampled).
    """
    logs = []
    for runs, other in _pairs(problems, planner, metric):
        mine, theirs = _mean_checks(runs), _mean_checks(other)
        if mine is not None and theirs is not None:
            logs.append(math.log(mine / theirs))
    if not logs:
        return "-"
    fewer, equal = sum(v < 0 for v in logs), sum(v == 0 for v in logs)
    ties = f" ({equal} equal)" if equal else ""
    low, high = np.exp(_bootstrap_mean(np.array(logs)))
    mean = math.exp(sum(logs) / len(logs))
    return f"{mean:.2f}x [{low:.2f}, {high:.2f}], {fewer}/{len(logs)}{ties}"


def _bootstrap_mean(values: np.ndarray, resamples: int = 10_000) -> tuple[float, float]:
    """95 % percentile-bootstrap interval of the mean of ``values`` (fixed seed)."""
    rng = np.random.default_rng(0)
    means = values[rng.integers(0, len(values), (resamples, len(values)))].mean(axis=1)
    low, high = np.percentile(means, [2.5, 97.5])
    return float(low), float(high)


def sign_test(more: int, fewer: int) -> float:
    """Two-sided exact sign test: the chance of a split at least this uneven, both equal."""
    n = more + fewer
    if n == 0:
        return 1.0
    tail = sum(math.comb(n, k) for k in range(min(more, fewer) + 1)) / 2**n
    return min(1.0, 2 * tail)


def _paired_success(problems: dict, planner: str, metric: str) -> str:
    """On how many problems ``metric`` solved a larger / smaller share of runs than Euclidean.

    ``p``: the two-sided sign test of that split (the chance of one at least as uneven if
    neither metric solved more often).
    """
    more = fewer = both = 0
    for runs, other in _pairs(problems, planner, metric):
        both += 1
        mine = sum(solved for solved, _ in runs) / len(runs)
        theirs = sum(solved for solved, _ in other) / len(other)
        more += mine > theirs
        fewer += mine < theirs
    if not both:
        return "-"
    return f"+{more} −{fewer} of {both}, p {sign_test(more, fewer):.2f}"


def _mean_checks(runs: list) -> float | None:
    checks = [c for solved, c in runs if solved and c is not None]
    return sum(checks) / len(checks) if checks else None


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robots", default="lshape,panda,iiwa14")
    p.add_argument("--problems", type=int, default=5)
    p.add_argument("--runs", type=int, default=2)
    p.add_argument("--time", type=float, default=5.0)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="bench/comparison")
    p.add_argument("--metrics", default="sv,euclidean")
    p.add_argument("--planners", default="prm,rrt,rrtconnect", help="of prm, lazyprm, rrt, ...")
    p.add_argument("--no-reference", action="store_true")
    p.add_argument("--workspace-resolution", type=float, default=None, metavar="M")
    p.add_argument("--range", default=None, metavar="R", help="RRT's step: length or N%% of extent")
    p.add_argument("--model", default="fast", help="SV′ network: pretrained variant or folder")
    p.add_argument("--also", nargs="*", default=[], help="output folders of earlier runs")
    p.add_argument("--no-run", action="store_true", help="only report the --also folders")
    p.add_argument("--quick", action="store_true")
    p.add_argument("--json", action="store_true")
    args = p.parse_args()
    if args.quick:
        args.problems, args.runs, args.time = 1, 1, 1.0
    rows = []
    problems: dict = {}  # robot -> {(problem, planner): [(solved, checks) of every run]}
    settings: dict = {k: {} for k in POOLED_ALIKE}  # parameter -> value -> its databases

    def read(robot: str, db: Path) -> None:
        for column, seen in settings.items():
            for value in _settings(db, column):
                seen.setdefault(value, []).append(str(db))
            if len(seen) > 1:
                p.error(f"databases differ in {column}, not pooled: {seen}")
        rows.extend({"robot": robot, **r} for r in summary(db))
        for key, runs in _problem_runs(db).items():  # databases may share problems: pool
            problems.setdefault(robot, {}).setdefault(key, []).extend(runs)

    started = time.perf_counter()
    for robot in args.robots.split(","):
        scenes = SCENES[robot][:1] if args.quick else SCENES[robot]
        out = Path(args.out) / robot
        for folder in args.also:
            earlier = Path(folder) / robot / f"{robot}.db"
            if earlier.is_file():
                read(robot, earlier)
        if args.no_run:
            continue
        # one process per robot: OMPL's RNG takes a seed only before its first use, so a
        # second robot in the same process would not run from --seed
        subprocess.run(
            [
                sys.executable, "-m", "sv_planning", "benchmark", "--robot", robot,
                "--scenes", *scenes, "--planners", args.planners,
                "--metrics", args.metrics, "--time", str(args.time), "--runs", str(args.runs),
                "--problems", str(args.problems), "--seed", str(args.seed), "--out", str(out),
                *(["--no-reference"] if args.no_reference else []),
                *(
                    ["--workspace-resolution", str(args.workspace_resolution)]
                    if args.workspace_resolution
                    else []
                ),
                *(["--range", args.range] if args.range else []),
                "--model", args.model,
            ],
            check=True,
            stdout=sys.stderr,
        )  # fmt: skip
        read(robot, out / f"{robot}.db")
    if not args.no_run:
        print(
            f"\n{args.problems} problems per scene (seeds {args.seed}..), {args.runs} runs "
            f"each, {args.time} s per run; {machine()}, OMPL {version('ompl')}; "
            f"{time.perf_counter() - started:.0f} s in all"
        )
    if args.also:
        print(f"pooled with {', '.join(args.also)}")
    print("; ".join(f"{POOLED_ALIKE[k][1]} {', '.join(v)}" for k, v in settings.items()))
    print("solved / attempts, collision checks per solved attempt\n")
    index = _pool(rows)
    metrics = [m for m in ("sv", "prefilter", "euclidean") if any(f"[{m}]" in k[2] for k in index)]
    names = {"sv": "SV′", "prefilter": "SV′ prefiltered", "euclidean": "Euclidean"}
    head = "| robot | scene | planner | " + " | ".join(names[m] for m in metrics)
    print(head + " | OMPL C++ (Euclidean) |\n|" + "---|" * (4 + len(metrics)))
    for robot, scene in sorted({(r["robot"], r["scene"]) for r in rows}):
        for planner in PLANNERS:
            if not any(k[2].startswith(f"{planner}[") for k in index):
                continue
            cells = [_cell(index.get((robot, scene, f"{planner}[{m}]"))) for m in metrics]
            cells.append(_cell(index.get((robot, scene, planner))))
            print(f"| {robot} | {scene} | {planner} | " + " | ".join(cells) + " |")
    print("\nEach robot's scenes pooled: runs solved, collision checks per solved run; checks")
    print("against Euclidean's on the problems both solved (geometric mean of the ratio,")
    print("[95 % bootstrap interval], problems with fewer / all, and with as many); and the")
    print("problems on which a larger (+) or smaller (−) share of runs was solved than with")
    print("Euclidean distance, with the sign test's two-sided p\n")
    ratios = [m for m in metrics if m != "euclidean"]
    head = "| robot | planner | " + " | ".join(names[m] for m in metrics) + " | OMPL C++ | "
    print(
        head
        + " | ".join(f"checks {names[m]} / Euclidean" for m in ratios)
        + "".join(f" | solved {names[m]} vs Euclidean" for m in ratios)
        + " |"
    )
    print("|" + "---|" * (3 + len(metrics) + 2 * len(ratios)))
    paired = []
    for robot in sorted({k[0] for k in index}):
        scenes = sorted({k[1] for k in index if k[0] == robot})
        for planner in PLANNERS:
            if not any(k[2].startswith(f"{planner}[") for k in index):
                continue
            cells = []
            for name in [f"{planner}[{m}]" for m in metrics] + [planner]:
                got = [index[(robot, sc, name)] for sc in scenes if (robot, sc, name) in index]
                solved, runs = sum(c["solved"] for c in got), sum(c["runs"] for c in got)
                total = sum(c["solved"] * (c["checks_per_solved"] or 0) for c in got)
                cell = f"{solved}/{runs}" if runs else "-"
                if solved and any(c["checks_per_solved"] for c in got):
                    cell += ", " + f"{total / solved:,.0f}".replace(",", " ")
                cells.append(cell)
            mine = problems.get(robot, {})
            entries = [
                {
                    "robot": robot,
                    "planner": planner,
                    "metric": m,
                    "checks": _paired(mine, planner, m),
                    "solved": _paired_success(mine, planner, m),
                }
                for m in ratios
            ]
            paired += entries
            cells += [e["checks"] for e in entries] + [e["solved"] for e in entries]
            print(f"| {robot} | {planner} | " + " | ".join(cells) + " |")
    if args.json:
        print(json.dumps({"settings": vars(args), "summary": rows, "paired": paired}))


if __name__ == "__main__":
    main()
