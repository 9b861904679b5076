"""The planning comparison of docs/results.md: SV′ against Euclidean distance, three robots.

    python -m benchmarks.planning.comparison [--problems 5] [--runs 2] [--time 5]
        [--out bench/comparison] [--robots lshape,panda,iiwa14] [--workspace-resolution M]
        [--scheduler tcp://HOST:8786 | --workers N] [--quick] [--json]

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
Euclidean pass keeps; ``embedding``: the swept-volume embedding's SV′;
``prefilter-embedding``: SV′ on the candidates the embedding keeps), ``--no-reference``
leaves out OMPL's planners, and ``--also DIR`` adds the databases of earlier runs (same
layout): cells of the same robot, scene and planner are pooled, so a second run with
other metrics or problems joins the first.
``--scenes`` runs other built-in scenes (such as the L-shape's ``narrow``) instead.
``--no-run`` only reports the ``--also`` folders; ``--plot DIR`` draws each robot's
success over time, every scene and folder pooled, to ``DIR/ROBOT_success.png``.
``--workspace-resolution M`` checks motions at states between which no point of the robot
moves more than M metres, instead of OMPL's C-space steps; ``--range R`` sets RRT's and
RRT-Connect's longest step (a C-space length, or ``N%`` of the maximum extent; OMPL's 20 %
by default); ``--model`` names the SV′ network (a pretrained variant such as ``fast1``, or
a checkpoint folder; ``fast`` by default). Databases checked by different validators, run
with different ranges, networks or time limits, are not pooled.
``--scheduler ADDRESS`` runs every problem as a task on that Dask cluster and ``--workers N``
on a ``LocalCluster`` of N one-thread processes (``sv-planning benchmark --scheduler`` /
``--workers``; the runs of our planners are the serial ones, since each draws from
``run_seed``; use at most one worker per core). The robots still run one after another.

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

A third table puts the same runs against the clock. "Solved in the same time" depends on
the budget, so it counts the runs solved within a tenth, a quarter and half of it (each
run's time to solution, as OMPL's benchmark records it) beside all solved runs; pairs each
problem's mean time to solution, an unsolved run counting as the whole budget, with
Euclidean distance's (+ where SV′ was faster, − where slower, problems that neither solved
left out, the sign test's p); and gives the ratio of the time to solution on the problems
both solved, as for the checks.
"""

from __future__ import annotations

import argparse
import math
import sqlite3
import subprocess
import sys
import time
from importlib.metadata import version
from pathlib import Path
from typing import NamedTuple

import numpy as np

from benchmarks.common import argument_parser, print_json
from sv_planning.benchmarking import draw_success, machine, pyplot, success_curve, summary

SCENES = {
    "lshape": ["window", "windows", "room"],
    "panda": ["bookshelf", "box_pick", "table_under_pick"],
    "iiwa14": ["bookshelf", "box_pick", "table_under_pick"],
}


#: The shares of the time limit at which the time table counts the runs solved (beside
#: all solved runs: OMPL counts a solution found as the limit passes, a few ms late).
BUDGET_SHARES = (0.1, 0.25, 0.5)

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


class Run(NamedTuple):
    """One benchmark run: solved or not, its collision checks, its time to solution (s)."""

    solved: bool
    checks: int | None
    time: float


def problem_runs(db: Path) -> dict:
    """{(problem, planner): [Run, ...]} of one database's runs."""
    con = sqlite3.connect(str(db))
    runs: dict = {}
    query = (
        "select e.name, p.name, r.solved, r.collision_checks, r.time from runs r"
        " join experiments e on r.experimentid = e.id"
        " join plannerConfigs p on r.plannerid = p.id"
    )
    for problem, planner, solved, checks, seconds in con.execute(query):
        key = (problem, planner.removeprefix("geometric_"))
        runs.setdefault(key, []).append(Run(bool(solved), checks, seconds))
    con.close()
    return runs


#: Experiment parameters that databases must share to be pooled: (value in databases made
#: before the parameter was recorded, how the report names it).
POOLED_ALIKE = {
    "motion_validator": ("C-space 0.005", "motions checked"),
    "tree_range": ("20%", "tree planners' range"),
    "sv_model": ("fast", "SV′ network"),
    "timelimit": ("5.0", "time limit (s)"),
}


def recorded_settings(db: Path, column: str) -> set[str]:
    """The values of an experiment parameter in a database (its default where not recorded)."""
    con = sqlite3.connect(str(db))
    columns = {r[1] for r in con.execute("pragma table_info(experiments)")}
    if column in columns:
        found = {str(r[0]) for r in con.execute(f"select distinct {column} from experiments")}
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


class Ratio(NamedTuple):
    """A paired ratio: geometric mean, its 95 % bootstrap interval, and the problem counts."""

    mean: float
    low: float
    high: float
    fewer: int
    equal: int
    problems: int


def paired_ratio(problems: dict, planner: str, metric: str, field: str = "checks"):
    """``metric`` against Euclidean on the problems both solved, as a :class:`Ratio`.

    ``field`` is the compared mean of each problem's solved runs (``checks`` or ``time``).
    The interval resamples problems. None where no problem was solved by both.
    """
    logs = []
    for runs, other in _pairs(problems, planner, metric):
        mine, theirs = _solved_mean(runs, field), _solved_mean(other, field)
        if mine is not None and theirs is not None:
            logs.append(math.log(mine / theirs))
    if not logs:
        return None
    low, high = np.exp(_bootstrap_mean(np.array(logs)))
    mean = math.exp(sum(logs) / len(logs))
    fewer, equal = sum(v < 0 for v in logs), sum(v == 0 for v in logs)
    return Ratio(mean, float(low), float(high), fewer, equal, len(logs))


def _paired(problems: dict, planner: str, metric: str, field: str = "checks") -> str:
    """:func:`paired_ratio` as the tables print it: mean [interval], fewer/all (equal)."""
    r = paired_ratio(problems, planner, metric, field)
    if r is None:
        return "-"
    ties = f" ({r.equal} equal)" if r.equal else ""
    return f"{r.mean:.2f}x [{r.low:.2f}, {r.high:.2f}], {r.fewer}/{r.problems}{ties}"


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
        mine = sum(r.solved for r in runs) / len(runs)
        theirs = sum(r.solved for r in other) / len(other)
        more += mine > theirs
        fewer += mine < theirs
    if not both:
        return "-"
    return f"+{more} −{fewer} of {both}, p {sign_test(more, fewer):.2f}"


def _paired_time(problems: dict, planner: str, metric: str, budget: float) -> str:
    """On how many problems ``metric`` was faster (+) / slower (−) than Euclidean distance.

    A problem's time is the mean over its runs of the time to solution, an unsolved run
    counting as the whole ``budget``; problems that neither metric solved are left out.
    """
    faster = slower = either = 0
    for runs, other in _pairs(problems, planner, metric):
        if not any(r.solved for r in runs + other):
            continue
        either += 1
        mine, theirs = _capped_time(runs, budget), _capped_time(other, budget)
        faster += mine < theirs
        slower += mine > theirs
    if not either:
        return "-"
    return f"+{faster} −{slower} of {either}, p {sign_test(faster, slower):.2f}"


def _capped_time(runs: list, budget: float) -> float:
    return sum(min(r.time, budget) if r.solved else budget for r in runs) / len(runs)


def solved_within(runs: list, budget: float, shares=BUDGET_SHARES) -> list[int]:
    """How many of ``runs`` were solved within each share of ``budget``."""
    return [sum(r.solved and r.time <= share * budget for r in runs) for share in shares]


def _solved_mean(runs: list, field: str = "checks") -> float | None:
    values = [getattr(r, field) for r in runs if r.solved and getattr(r, field) is not None]
    return sum(values) / len(values) if values else None


def _check_robots_and_scenes(p: argparse.ArgumentParser, args) -> None:
    """Refuse unknown robots, and scenes that are neither built in nor a folder, up front."""
    for robot in args.robots.split(","):
        if robot not in SCENES:
            p.error(f"unknown robot {robot!r}; this comparison runs {', '.join(SCENES)}")
        if not args.scenes or args.no_run:
            continue
        from sv_planning import load_robot
        from sv_planning.planning.generators import available_scenes

        built_in = available_scenes(load_robot(robot))
        for scene in args.scenes.split(","):
            if scene not in built_in and not Path(scene).is_dir():
                p.error(
                    f"{scene!r} is not a scene of {robot} ({', '.join(built_in)}) "
                    "nor a folder of MoveIt problems"
                )


def main() -> None:
    p = argument_parser(__doc__, quick="a smoke run")
    p.add_argument("--robots", default="lshape,panda,iiwa14")
    p.add_argument("--scenes", default=None, help="comma list instead of each robot's three")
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
    p.add_argument("--plot", default=None, metavar="DIR", help="pooled success-over-time PNGs")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run the problems on this Dask cluster")
    p.add_argument("--workers", type=int, default=None, help="on a LocalCluster of N processes")
    args = p.parse_args()
    if args.scheduler and args.workers:
        p.error("give --scheduler or --workers, not both")
    if args.quick:
        args.problems, args.runs, args.time = 1, 1, 1.0
    _check_robots_and_scenes(p, args)
    rows = []
    problems: dict = {}  # robot -> {(problem, planner): [Run of every run]}
    settings: dict = {k: {} for k in POOLED_ALIKE}  # parameter -> value -> its databases

    def read(robot: str, db: Path) -> None:
        for column, seen in settings.items():
            for value in recorded_settings(db, column):
                seen.setdefault(value, []).append(str(db))
            if len(seen) > 1:
                p.error(f"databases differ in {column}, not pooled: {seen}")
        rows.extend({"robot": robot, **r} for r in summary(db))
        for key, runs in problem_runs(db).items():  # databases may share problems: pool
            problems.setdefault(robot, {}).setdefault(key, []).extend(runs)

    started = time.perf_counter()
    for robot in args.robots.split(","):
        scenes = args.scenes.split(",") if args.scenes else SCENES[robot]
        scenes = scenes[:1] if args.quick else scenes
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
                    else ["--ompl-validator"]
                ),
                *(["--range", args.range] if args.range else []),
                *(["--scheduler", args.scheduler] if args.scheduler else []),
                *(["--workers", str(args.workers)] if args.workers else []),
                "--model", args.model,
            ],
            check=True,
            stdout=sys.stderr,
        )  # fmt: skip
        read(robot, out / f"{robot}.db")
    if not args.no_run:
        print(
            f"\n{args.problems} problems per scene (seeds {args.seed}..), {args.runs} runs "
            f"each, {args.time} s per run; "
            + (f"on the Dask cluster {args.scheduler}; " if args.scheduler else "")
            + (f"on {args.workers} local Dask workers; " if args.workers else "")
            + f"{machine()}, OMPL {version('ompl')}; "
            f"{time.perf_counter() - started:.0f} s in all"
        )
    if args.also:
        print(f"pooled with {', '.join(args.also)}")
    print("; ".join(f"{POOLED_ALIKE[k][1]} {', '.join(v)}" for k, v in settings.items()))
    print("solved / attempts, collision checks per solved attempt\n")
    index = _pool(rows)
    known = ("sv", "prefilter", "prefilter-embedding", "embedding", "euclidean")
    metrics = [m for m in known if any(f"[{m}]" in k[2] for k in index)]
    names = {"sv": "SV′", "prefilter": "SV′ prefiltered", "euclidean": "Euclidean",
             "embedding": "SV′ embedding",
             "prefilter-embedding": "SV′ prefiltered by the embedding"}  # fmt: skip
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
    limits = settings["timelimit"]
    budget = float(next(iter(limits))) if len(limits) == 1 else None
    timed = _time_table(problems, metrics, names, budget) if budget else []
    if args.plot and budget:
        validator = ", ".join(settings["motion_validator"])
        for robot, runs in sorted(problems.items()):
            note = f"motions checked: {validator}"
            path = Path(args.plot) / f"{robot}_success.png"
            print(f"wrote {plot_success(runs, budget, path, robot, note)} ({note})")
    print_json(args, {"settings": vars(args), "summary": rows, "paired": paired, "time": timed})


def plot_success(runs: dict, budget: float, path: Path, robot: str, note: str = "") -> Path:
    """One robot's success over time, every scene and set pooled, a panel per planner.

    ``runs``: {(problem, planner): [Run, ...]}; ``note`` heads the figure. SV′ solid,
    Euclidean dashed, prefiltered dash-dot, OMPL's C++ planners dotted, as in
    ``sv-planning benchmark``'s plots.
    """
    times = {
        name: [r.time if r.solved else math.inf for r in rs]
        for name, rs in _by_planner(runs).items()
    }
    last = max([budget] + [t for ts in times.values() for t in ts if t < math.inf])
    grid = np.linspace(0.0, last, 201)
    panels = [p for p in PLANNERS if any(n.partition("[")[0] == p for n in times)]
    plt = pyplot()
    columns = min(3, len(panels))
    rows = -(-len(panels) // columns)
    fig, axes = plt.subplots(rows, columns, figsize=(4.5 * columns, 4 * rows), squeeze=False)
    for ax in axes.flat[len(panels) :]:
        ax.axis("off")
    for ax, planner in zip(axes.flat, panels):
        mine = {n: ts for n, ts in sorted(times.items()) if n.partition("[")[0] == planner}
        curves = {n: (grid, success_curve(ts, grid)) for n, ts in mine.items()}
        runs_each = "/".join(sorted({str(len(ts)) for ts in mine.values()}))
        draw_success(ax, curves, f"{robot}: {planner}, {runs_each} runs each")
        ax.legend(fontsize=7, loc="lower right")
    if note:
        fig.suptitle(note)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _by_planner(runs: dict) -> dict:
    """{planner: [Run, ...]}: one robot's {(problem, planner): [Run, ...]} pooled over problems."""
    pooled: dict = {}
    for (_, name), rs in runs.items():
        pooled.setdefault(name, []).extend(rs)
    return pooled


def _time_table(problems: dict, metrics: list[str], names: dict, budget: float) -> list[dict]:
    """Print the time table (see the module's docstring); return its rows."""
    shares = [f"≤ {share * budget:g} s" for share in BUDGET_SHARES]
    print("\nEach robot's scenes pooled, against the clock: runs solved within a tenth, a")
    print("quarter and half of the time limit, and in all; problems on which SV′ was faster")
    print("(+) or slower (−) than Euclidean distance, an unsolved run counting as the whole")
    print("limit, with the sign test's p; time to solution against Euclidean's on the problems")
    print("both solved (geometric mean of the ratio, [95 % bootstrap interval])\n")
    head = " | ".join([*shares, f"solved ({budget:g} s)", "faster", "time / Euclidean"])
    print(f"| robot | planner | metric | {head} |")
    print("|" + "---|" * (6 + len(shares)))
    table = []
    for robot in sorted(problems):
        mine = problems[robot]
        pooled = _by_planner(mine)
        for planner in PLANNERS:
            for m in [*metrics, None]:
                runs = pooled.get(f"{planner}[{m}]" if m else planner)
                if not runs:
                    continue
                paired = m not in (None, "euclidean")
                row = {
                    "robot": robot,
                    "planner": planner,
                    "metric": m or "ompl",
                    "runs": len(runs),
                    "solved_within": dict(zip(shares, solved_within(runs, budget))),
                    "solved": sum(r.solved for r in runs),
                    "faster": _paired_time(mine, planner, m, budget) if paired else "-",
                    "time": _paired(mine, planner, m, "time") if paired else "-",
                }
                table.append(row)
                counts = [*row["solved_within"].values(), row["solved"]]
                counts = [f"{n}/{len(runs)}" for n in counts]
                label = names[m] if m else "OMPL C++"
                cells = [robot, planner, label, *counts, row["faster"], row["time"]]
                print("| " + " | ".join(cells) + " |")
    return table


if __name__ == "__main__":
    main()
