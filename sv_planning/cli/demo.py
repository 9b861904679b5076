"""``sv-planning demo``: labels against the network, then planning with SV′ and Euclidean."""

from __future__ import annotations

import argparse
import json

import numpy as np

from ._common import add_output_args


def add_parser(sub) -> argparse.ArgumentParser:
    """Add ``demo`` and its options to the subparsers ``sub``."""
    p = sub.add_parser("demo", help="the main job: learned SV, then planning with it")
    p.add_argument("--pairs", type=int, default=20, help="labeled motions per robot (20)")
    p.add_argument("--seeds", type=int, default=3, help="runs per planning problem (3)")
    p.add_argument("--time", type=float, default=5.0, help="seconds per planning run (5)")
    p.add_argument("--out", default="demo-output", help="folder for the plots")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--paper",
        action="store_true",
        help="plan with the paper's configuration: exact SV′ from the paper-size networks, "
        "OMPL's motion validator (default: the pretrained swept-volume embedding, motions "
        "checked every 0.07 m)",
    )
    add_output_args(p, "no progress bars")
    p.set_defaults(func=run)
    return p


def run(args) -> int:
    """Run ``sv-planning demo`` with the parsed ``args``; returns the exit status."""
    from pathlib import Path

    from ..demo import label_versus_network, paired, planning_comparison, plot, summarize
    from ._common import PAPER, RECOMMENDED

    rng = np.random.default_rng(args.seed)
    labels = label_versus_network(args.pairs, rng, args.quiet)
    print(
        f"\n1. swept volume of {args.pairs} uniformly random motions per robot: labeler "
        "(Δ = 0.025 m, N = 100) and pretrained network"
    )
    print(f"{'robot':8} {'mean SV m³':>11} {'ms/label':>9} {'SV′ mean rel. error':>20}")
    for r in labels:
        mre = f"{100 * r['mre']:.1f} %" if "mre" in r else "no model"
        print(f"{r['robot']:8} {r['sv_mean']:11.4f} {r['label_s'] * 1e3:9.2f} {mre:>20}")
    config = PAPER if args.paper else RECOMMENDED
    runs = planning_comparison(args.seeds, args.time, args.quiet, **config)
    table = summarize(runs)
    rows = paired(runs)
    validator = (
        f"motions checked every {config['workspace_resolution']} m of displacement"
        if config["workspace_resolution"]
        else "OMPL's motion validator"
    )
    metric = {
        "embedding": "the SV′ embedding (models/ROBOT/embed)",
        "prefilter": f"SV′ prefiltered from the {config['model']} networks",
    }.get(config["metric"], f"exact SV′ from the {config['model']} networks")
    print(
        f"\n2. planning, {args.time} s per run: {metric} "
        f"against Euclidean distance on the same samples, {validator} (Panda: the shipped "
        f"table problem x {args.seeds} and {args.seeds} generated bookshelf; iiwa: "
        f"{args.seeds} bookshelf; L-shape: {args.seeds} window)"
    )
    print(
        f"{'robot':7} {'planner':18} {'solved SV′ / Eucl.':>19} {'checks SV′/Eucl.':>17} "
        f"{'(runs both solved)':>19}"
    )
    for r in rows:
        ratio = f"{r['checks_ratio']:.2f}x" if r["checks_ratio"] is not None else "-"
        mark = " ✓" if r["goal"] else ""
        print(
            f"{r['robot']:7} {r['planner']:18} {r['solved_sv']:>8} / {r['solved_euclidean']:<3} "
            f"of {r['runs']:<3} {ratio:>9}{mark:2} {r['both_solved']:>12}"
        )
    print(
        "✓: SV′ solved at least as many runs with fewer collision checks (the goal of "
        "docs/results.md). A few problems only: docs/results.md pools 60-180 per cell."
    )
    print(
        f"\n{'robot':7} {'planner':18} {'metric':10} {'solved':>7} {'median s':>9} "
        f"{'checks':>7} {'fail %':>7} {'length':>7} {'path SV′':>9}"
    )
    fmt = lambda v, f: format(v, f) if v is not None else "-"  # noqa: E731
    for r in table:
        fail = 100 * r["local_failure_share"] if r["local_failure_share"] is not None else None
        name = config["metric"] if r["metric"] == "sv" else r["metric"]  # the SV′ side's metric
        print(
            f"{r['robot']:7} {r['planner']:18} {name:10} {r['solved']:3d}/{r['runs']:<3d} "
            f"{fmt(r['median_time'], '9.3f')} {fmt(r['median_checks'], '7.0f')} "
            f"{fmt(fail, '7.1f')} {fmt(r['median_path_length'], '7.2f')} "
            f"{fmt(r['median_path_sv'], '9.3f')}"
        )
    png = plot(runs, Path(args.out) / "demo_planning.png")
    print(f"\nplots: {png}")
    if args.json:
        print(json.dumps({"labels": labels, "configuration": config, "paired": rows,
                          "planning": table}))  # fmt: skip
    return 0
