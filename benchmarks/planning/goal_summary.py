"""The goal table of docs/results.md ("Where SV′ meets the goal"), from its sets' databases.

    python -m benchmarks.planning.goal_summary [--bench bench] [--rows current|exact]
        [--metrics M,...] [--plot PNG] [--json]

Runs nothing: each row of :data:`ROWS` names a planner, a metric, a motion validator and,
per robot, the benchmark sets (``BENCH/comparison-SET/ROBOT/ROBOT.db``, written by the
``benchmarks.planning.comparison`` commands in docs/results.md) whose runs it pools. A cell gives
the runs solved with SV′ and with Euclidean distance, SV′'s collision checks against
Euclidean distance's on the problems both solved (geometric mean of the ratio, 95 %
bootstrap interval), as ``benchmarks.planning.comparison`` computes them, ✓ where SV′ solves at
least as many runs with a ratio below 1 (the goal of the planning benchmark), and last its
time to solution against Euclidean distance's on the same problems (geometric mean).
Databases that differ in validator, range, network or time limit are refused, as that
script refuses to pool them. ``--rows exact`` gives the table of the sets measured with the
exact collision check (:data:`EXACT_ROWS`). ``--plot`` draws the table as a PNG (a cell's
colour: the checks ratio); ``--json`` prints every cell as one JSON object on the last line;
``--metrics embedding`` prints (and draws) only the rows of those metrics, so only their sets
need to be there. It runs no planner, so it has no ``--quick``."""

from __future__ import annotations

import math
from pathlib import Path

from benchmarks.common import argument_parser, markdown_head, print_json
from benchmarks.planning import comparison

ROBOTS = ("lshape", "iiwa14", "panda")

#: (planner label, planner, metric, validator, {robot: set names}); a robot left out has
#: no cell. Set names: "y…" ran OMPL's validator, "x…" the workspace validator at 0.07 m;
#: "…k-tree" and "…k-prm" ran with the default collision check (broad phase, then Coal;
#: docs/collision.md), SV′ from `fast1`; "…-ee" ran the embedding and Euclidean distance
#: again on the same problems and samples, so that the embedding's time ratios pair runs of
#: one set (sets run at different times pair runs on a machine whose speed may differ);
#: "xk-narrow-e" is the narrow passage's, the embedding beside Euclidean distance.
ALL = ("lshape", "iiwa14", "panda")
ROWS = [
    ("Lazy PRM, heaviest edge first", "LazyPRMheaviest", "prefilter", "OMPL's",
     dict.fromkeys(ALL, ["yk-prm"])),
    ("Lazy PRM, heaviest edge first", "LazyPRMheaviest", "prefilter", "workspace",
     dict.fromkeys(ALL, ["xk-prm"])),
    ("RRT", "RRT", "sv", "OMPL's", dict.fromkeys(ALL, ["yk-tree"])),
    ("RRT", "RRT", "sv", "workspace", dict.fromkeys(ALL, ["xk-tree"])),
    ("RRT", "RRT", "prefilter", "OMPL's", dict.fromkeys(ALL, ["yk-tree"])),
    ("RRT", "RRT", "prefilter", "workspace", dict.fromkeys(ALL, ["xk-tree"])),
    ("RRT-Connect backing off", "RRTConnectBackoff", "sv", "OMPL's",
     dict.fromkeys(ALL, ["yk-tree"])),
    ("RRT-Connect backing off", "RRTConnectBackoff", "sv", "workspace",
     dict.fromkeys(ALL, ["xk-tree"])),
    ("RRT-Connect backing off", "RRTConnectBackoff", "prefilter", "OMPL's",
     dict.fromkeys(ALL, ["yk-tree"])),
    ("RRT-Connect backing off", "RRTConnectBackoff", "prefilter", "workspace",
     dict.fromkeys(ALL, ["xk-tree"])),
    ("PRMcomponents", "PRMcomponents", "sv", "OMPL's", dict.fromkeys(ALL, ["yk-prm"])),
    ("PRMcomponents", "PRMcomponents", "sv", "workspace", dict.fromkeys(ALL, ["xk-prm"])),
    ("Lazy PRM, heaviest edge first", "LazyPRMheaviest", "embedding", "OMPL's",
     dict.fromkeys(ALL, ["yk-prm-ee"])),
    ("Lazy PRM, heaviest edge first", "LazyPRMheaviest", "embedding", "workspace",
     dict.fromkeys(ALL, ["xk-prm-ee"])),
    ("RRT", "RRT", "embedding", "OMPL's", dict.fromkeys(ALL, ["yk-tree-ee"])),
    ("RRT", "RRT", "embedding", "workspace", dict.fromkeys(ALL, ["xk-tree-ee"])),
    ("RRT-Connect backing off", "RRTConnectBackoff", "embedding", "OMPL's",
     dict.fromkeys(ALL, ["yk-tree-ee"])),
    ("RRT-Connect backing off", "RRTConnectBackoff", "embedding", "workspace",
     dict.fromkeys(ALL, ["xk-tree-ee"])),
    ("Lazy PRM, heaviest edge first, narrow passage", "LazyPRMheaviest", "embedding",
     "workspace", {"lshape": ["xk-narrow-e"]}),
    ("RRT, narrow passage", "RRT", "embedding", "workspace", {"lshape": ["xk-narrow-e"]}),
]  # fmt: skip

#: The same table from the sets measured with the exact collision check (``--rows exact``;
#: docs/results.md's sets): prefixed "x" the workspace validator at 0.07 m, "y" and "n"
#: OMPL's; the L-shape's Lazy PRM and PRMcomponents sets (Y, Y2, X, X2) ran the `fast`
#: network, every other set `fast1`.
EXACT_ROWS = [
    ("Lazy PRM, heaviest edge first", "LazyPRMheaviest", "prefilter", "OMPL's",
     {"lshape": ["y", "y2"], "iiwa14": ["ylf", "ylfp"], "panda": ["ylf", "ylfp"]}),
    ("Lazy PRM, heaviest edge first", "LazyPRMheaviest", "prefilter", "workspace",
     {"lshape": ["x", "x2"], "iiwa14": ["xlf", "xlfp"], "panda": ["xlf", "xlfp"]}),
    ("RRT", "RRT", "sv", "OMPL's",
     {"lshape": ["yf-lshape"], "iiwa14": ["yf", "yf2"], "panda": ["yf", "yf2"]}),
    ("RRT", "RRT", "sv", "workspace",
     {"lshape": ["xf-lshape"], "iiwa14": ["xf", "xf2"], "panda": ["xf", "xf2"]}),
    ("RRT", "RRT", "prefilter", "OMPL's",
     {"lshape": ["yf-lshape", "yfp-lshape"], "iiwa14": ["yf", "yf2", "yfp", "yf2p"],
      "panda": ["yf", "yf2", "yfp", "yf2p"]}),
    ("RRT", "RRT", "prefilter", "workspace",
     {"lshape": ["xf-lshape", "xfp-lshape"], "iiwa14": ["xf", "xf2", "xfp", "xf2p"],
      "panda": ["xf", "xf2", "xfp", "xf2p"]}),
    ("RRT-Connect backing off", "RRTConnectBackoff", "sv", "OMPL's",
     {"lshape": ["yb-lshape", "yb2-lshape"], "iiwa14": ["yb", "yb2", "yb3", "yb4"],
      "panda": ["yb", "yb2", "yb3", "yb4"]}),
    ("RRT-Connect backing off", "RRTConnectBackoff", "sv", "workspace",
     {"lshape": ["xb-lshape", "xb2-lshape"], "iiwa14": ["xb", "xb2", "xb3", "xb4"],
      "panda": ["xb", "xb2", "xb3", "xb4"]}),
    ("RRT-Connect backing off", "RRTConnectBackoff", "prefilter", "OMPL's",
     {"lshape": ["yb-lshape", "yb2-lshape", "ybp-lshape"],
      "iiwa14": ["yb", "yb2", "yb3", "yb4", "ybp"], "panda": ["yb", "yb2", "yb3", "yb4", "ybp"]}),
    ("RRT-Connect backing off", "RRTConnectBackoff", "prefilter", "workspace",
     {"lshape": ["xb-lshape", "xb2-lshape", "xbp-lshape"],
      "iiwa14": ["xb", "xb2", "xb3", "xb4", "xbp"], "panda": ["xb", "xb2", "xb3", "xb4", "xbp"]}),
    ("PRMcomponents", "PRMcomponents", "sv", "OMPL's",
     {"lshape": ["y"], "iiwa14": ["ypf"], "panda": ["ypf"]}),
    ("PRMcomponents", "PRMcomponents", "sv", "workspace",
     {"lshape": ["x"], "iiwa14": ["xpf"], "panda": ["xpf"]}),
    ("Lazy PRM, heaviest edge first, narrow passage", "LazyPRMheaviest", "prefilter", "OMPL's",
     {"lshape": ["n", "np", "n2"]}),
    ("Lazy PRM, heaviest edge first, narrow passage", "LazyPRMheaviest", "prefilter",
     "workspace", {"lshape": ["xn", "xnp", "xn2"]}),
    ("Lazy PRM, heaviest edge first", "LazyPRMheaviest", "embedding", "OMPL's",
     {"lshape": ["ye-ompl"], "iiwa14": ["ye-ompl"], "panda": ["ye-ompl"]}),
    ("Lazy PRM, heaviest edge first", "LazyPRMheaviest", "embedding", "workspace",
     {"lshape": ["xe-prm"], "iiwa14": ["xe-prm"], "panda": ["xe-prm"]}),
    ("RRT", "RRT", "embedding", "OMPL's",
     {"lshape": ["ye-ompl"], "iiwa14": ["ye-ompl"], "panda": ["ye-ompl"]}),
    ("RRT", "RRT", "embedding", "workspace",
     {"iiwa14": ["xe-rrt"], "panda": ["xe-rrt"]}),
    ("RRT-Connect backing off", "RRTConnectBackoff", "embedding", "OMPL's",
     {"lshape": ["ye-ompl"], "iiwa14": ["ye-ompl"], "panda": ["ye-ompl"]}),
    ("RRT-Connect backing off", "RRTConnectBackoff", "embedding", "workspace",
     {"iiwa14": ["xe-rrtconnectbackoff"], "panda": ["xe-rrtconnectbackoff"]}),
    ("Lazy PRM, heaviest edge first, narrow passage", "LazyPRMheaviest", "embedding",
     "workspace", {"lshape": ["xe-narrow"]}),
    ("RRT, narrow passage", "RRT", "embedding", "workspace", {"lshape": ["xe-narrow"]}),
]  # fmt: skip

METRIC_NAMES = {"sv": "SV′", "prefilter": "SV′ prefiltered", "embedding": "SV′ embedding"}


def _problems(bench: Path, robot: str, sets: list[str]) -> dict:
    """{(problem, planner): [Run, ...]} pooled over the sets' databases of ``robot``.

    Raises:
        SystemExit: a database is missing, or the databases differ in a setting that
            ``benchmarks.planning.comparison`` refuses to pool.
    """
    problems: dict = {}
    seen: dict = {column: set() for column in comparison.POOLED_ALIKE}
    for name in sets:
        db = bench / f"comparison-{name}" / robot / f"{robot}.db"
        if not db.is_file():
            raise SystemExit(f"goal_summary: no {db} (run the set's command in docs/results.md)")
        for column in seen:
            seen[column] |= comparison.recorded_settings(db, column)
        for key, runs in comparison.problem_runs(db).items():
            problems.setdefault(key, []).extend(runs)
    differ = {column: sorted(values) for column, values in seen.items() if len(values) > 1}
    if differ:
        raise SystemExit(f"goal_summary: {robot} sets {sets} differ in {differ}, not pooled")
    return problems


def _runs(problems: dict, planner: str, metric: str) -> list:
    return [
        r for (_, name), runs in problems.items() if name == f"{planner}[{metric}]" for r in runs
    ]


def cell(problems: dict, planner: str, metric: str) -> dict:
    """Runs solved with ``metric`` and with Euclidean distance, and the paired checks ratio."""
    mine, theirs = _runs(problems, planner, metric), _runs(problems, planner, "euclidean")
    solved, solved_euclidean = sum(r.solved for r in mine), sum(r.solved for r in theirs)
    r = comparison.paired_ratio(problems, planner, metric)
    ratio, low, high = (r.mean, r.low, r.high) if r else (math.nan,) * 3
    t = comparison.paired_ratio(problems, planner, metric, field="time")
    return {
        "runs": len(mine),
        "solved": solved,
        "solved_euclidean": solved_euclidean,
        "checks_ratio": ratio,
        "interval": [low, high],
        "time_ratio": t.mean if t else math.nan,
        "time_interval": [t.low, t.high] if t else [math.nan, math.nan],
        "goal": solved >= solved_euclidean and ratio < 1,
    }


def _text(c: dict | None, total: bool) -> str:
    if c is None:
        return ""
    of = f" of {c['runs']}" if total else ""
    mark = " ✓" if c["goal"] else ""
    checks = f"{c['solved']} / {c['solved_euclidean']}{of}, {c['checks_ratio']:.2f}×{mark}"
    return f"{checks}; time {c['time_ratio']:.2f}×"


def plot(table: list[dict], path: Path) -> Path:
    """The table as coloured cells: green where SV′ needs fewer checks, red where more."""
    from sv_planning.benchmarking import pyplot

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(14, 0.55 * len(table) + 1.4))
    cmap = plt.get_cmap("RdYlGn_r")
    for i, row in enumerate(table):
        for j, robot in enumerate(ROBOTS):
            c = row["cells"].get(robot)
            if c is None:
                continue
            shade = min(max((math.log(c["checks_ratio"]) / math.log(2) + 1) / 2, 0), 1)
            ax.add_patch(plt.Rectangle((j, i), 1, 1, color=cmap(shade), alpha=0.55))
            weight = "bold" if c["goal"] else "normal"
            ax.text(j + 0.5, i + 0.5, _text(c, False).replace("; ", "\n"), ha="center",
                    va="center", fontsize=8, weight=weight)  # fmt: skip
    ax.set_xlim(0, len(ROBOTS))
    ax.set_ylim(len(table), 0)
    ax.set_xticks([j + 0.5 for j in range(len(ROBOTS))], ROBOTS)
    ax.xaxis.tick_top()
    labels = [f"{r['planner']}; {METRIC_NAMES[r['metric']]}; {r['validator']}" for r in table]
    ax.set_yticks([i + 0.5 for i in range(len(table))], labels, fontsize=9)
    ax.tick_params(length=0)
    for spine in ax.spines.values():
        spine.set_visible(False)
    ax.set_title(
        "runs solved with SV′ / with Euclidean distance, SV′'s checks on the problems both solved\n"
        "against Euclidean distance's (green: fewer, red: more; bold ✓: the goal holds), then\n"
        "its time to solution against Euclidean distance's",
        fontsize=9,
        pad=24,
    )
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def main() -> None:
    p = argument_parser(__doc__)
    p.add_argument("--bench", default="bench", help="folder holding the comparison-SET folders")
    p.add_argument("--plot", default=None, metavar="PNG", help="draw the table to this file")
    p.add_argument("--metrics", default=None, help="only the rows of these metrics (comma list)")
    p.add_argument("--rows", choices=("current", "exact"), default="current",
                   help="the sets of the default collision check, or of the exact one")  # fmt: skip
    args = p.parse_args()
    bench = Path(args.bench)
    table = []
    keep = set(args.metrics.split(",")) if args.metrics else None
    for label, planner, metric, validator, sets in ROWS if args.rows == "current" else EXACT_ROWS:
        if keep is not None and metric not in keep:
            continue
        cells = {
            robot: cell(_problems(bench, robot, names), planner, metric)
            for robot, names in sets.items()
        }
        table.append({"planner": label, "metric": metric, "validator": validator, "cells": cells})
    print(markdown_head("planner, metric", "motion validator", *ROBOTS))
    for i, row in enumerate(table):
        key = (row["planner"], row["metric"])
        first = i == 0 or (table[i - 1]["planner"], table[i - 1]["metric"]) != key
        name = f"{row['planner']}; {METRIC_NAMES[row['metric']]}" if first else ""
        texts = [_text(row["cells"].get(robot), first) for robot in ROBOTS]
        print(f"| {name} | {row['validator']} | " + " | ".join(texts) + " |")
    if args.plot:
        print(f"plot: {plot(table, Path(args.plot))}")
    print_json(args, table)


if __name__ == "__main__":
    main()
