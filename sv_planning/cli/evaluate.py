"""``sv-planning evaluate``: score a checkpoint on held-out datasets, draw Figures 3 and 4."""

from __future__ import annotations

import argparse
import json

from ._common import add_allow_changed_robot, add_json_arg, units_of


def add_parser(sub) -> argparse.ArgumentParser:
    """Add ``evaluate`` and its options to the subparsers ``sub``."""
    p = sub.add_parser("evaluate", help="score a checkpoint on held-out datasets")
    p.add_argument("--model", required=True, help="checkpoint folder")
    p.add_argument(
        "--data",
        required=True,
        nargs="+",
        help="dataset folders, optionally NAME=PATH; the first is drawn",
    )
    p.add_argument("--figures", help="folder for the Figure 3 and 4 PNGs")
    p.add_argument("--save", action="store_true", help="store the metrics in the checkpoint")
    add_allow_changed_robot(p)
    add_json_arg(p)
    p.set_defaults(func=run)
    return p


def run(args) -> int:
    """Run ``sv-planning evaluate`` with the parsed ``args``; returns the exit status."""
    from ..learn.checkpoint import CheckpointError, load_checkpoint, save_metrics
    from ..learn.dataset import load_dataset
    from ..learn.evaluate import evaluate, figures

    model = load_checkpoint(args.model)  # a pairwise network or an embedding
    datasets = {}
    for item in args.data:
        name, _, path = item.rpartition("=")
        ds = load_dataset(path)
        made_for = ds.manifest["robot"]["name"]
        if made_for != model.robot_name:
            raise CheckpointError(
                f"{path} holds motions of {made_for!r}; the model was made for {model.robot_name!r}"
            )
        labeled, trained = ds.manifest["robot"].get("sha256"), model.meta["robot"].get("sha256")
        if labeled and trained and labeled != trained and not args.allow_changed_robot:
            raise CheckpointError(
                f"{path} holds motions of {made_for!r} whose files hashed to {labeled[:12]}...; "
                f"the model was trained for files that hashed to {trained[:12]}...: the robot "
                "changed in between (--allow-changed-robot evaluates anyway)"
            )
        datasets[name or path.rstrip("/").split("/")[-1]] = ds
    results = evaluate(model, datasets)
    _, volume = units_of(model.robot_spec)
    print(f"{model} on held-out data")
    for name, m in results.items():
        if "recall@10" in m:
            print(
                f"  {name:14} recall@10 {m['recall@10']:.3f} "
                f"(Euclidean {m['recall@10_euclidean']:.3f}) "
                f"over {m['queries']} queries x {m['candidates']} candidates"
            )
        else:
            print(
                f"  {name:14} MAE {m['mae']:.5f} {volume}  MRE {100 * m['mre']:.2f} %"
                f"  R² {m['r2']:.4f}"
                f"  Spearman {m['spearman']:.4f} (Euclidean {m['spearman_euclidean']:.4f})"
                f"  n = {m['rows']}"
            )
    if args.figures:
        first = next(iter(datasets.values()))
        for f in figures(model, first, args.figures):
            print(f"  wrote {f}")
    if args.save:
        save_metrics(args.model, results)
        print(f"  metrics saved in {args.model}")
    if args.json:
        print(json.dumps(results))
    return 0
