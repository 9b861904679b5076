"""The accuracy table of docs/learning.md: every pretrained checkpoint on held-out motions.

    python -m benchmarks.learning.accuracy [--robots lshape,iiwa14,panda] [--data data] [--quick]
        [--json]

For each robot and each checkpoint in models/ROBOT/{default,fast,fast1}: mean relative error, R²
and Spearman ρ on uniform and on short motions, and neighbour recall@10 among 200
candidates (uniform and nearby), with Euclidean C-space distance's ρ and recall beside.
The held-out sets are the ones scripts/make_datasets.sh labels (same seeds and sizes):
read from ``--data``/ROBOT/{test-uniform,test-short,recall-uniform,recall-short} when they
are there, labeled into that folder otherwise (resumable, all cores). ``--quick`` labels
small sets of the same kinds (200 uniform, 200 short, 5 x 200 recall) in a temporary folder
instead: a smoke run, its figures noisier than the table's.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from benchmarks.common import argument_parser, held_out, print_json
from sv_planning.learn.checkpoint import CheckpointError, load_pretrained
from sv_planning.learn.evaluate import evaluate

#: The held-out sets of the table, labeled as scripts/make_datasets.sh labels them
#: (:data:`benchmarks.common.HELD_OUT`)
SETS = ("uniform", "short", "recall-uniform", "recall-short")


def main() -> None:
    p = argument_parser(__doc__, quick="a smoke run")
    p.add_argument("--robots", default="lshape,iiwa14,panda")
    p.add_argument("--data", default="data", help="folder of the held-out sets")
    args = p.parse_args()
    tmp = tempfile.TemporaryDirectory() if args.quick else None
    root = Path(tmp.name) if tmp else Path(args.data)
    rows = []
    for robot in args.robots.split(","):
        # labels what is missing, if anything
        data = held_out(robot, root, SETS, label=True, quick=args.quick, progress=True)
        for variant in ("default", "fast", "fast1"):
            try:
                model = load_pretrained(robot, variant)
            except CheckpointError as exc:
                print(f"{robot} {variant}: {exc}")
                continue
            m = evaluate(model, data)
            rows.append(
                {
                    "robot": robot,
                    "variant": variant,
                    "hidden": list(model.net.arch.hidden),
                    "features": model.net.arch.features,
                    **{name: m[name] for name in SETS},
                }
            )
    print(
        f"\n{'robot':7} {'network':22} {'uniform MRE':>11} {'R²':>6} {'ρ (Eucl.)':>14} "
        f"{'short MRE':>9} {'R²':>6} {'recall unif. (Eucl.)':>21} {'recall short (Eucl.)':>21}"
    )
    for r in rows:
        u, s, ru, rs = (r[k] for k in SETS)
        net = "-".join(map(str, r["hidden"])) + ("" if r["features"] != "path" else " path")
        net += " one order" if r["variant"] == "fast1" else ""
        print(
            f"{r['robot']:7} {net:22} {100 * u['mre']:10.2f}% {u['r2']:6.3f} "
            f"{u['spearman']:6.3f} ({u['spearman_euclidean']:.3f}) {100 * s['mre']:8.2f}% "
            f"{s['r2']:6.3f} {ru['recall@10']:12.3f} ({ru['recall@10_euclidean']:.3f}) "
            f"{rs['recall@10']:12.3f} ({rs['recall@10_euclidean']:.3f})"
        )
    print_json(args, {"quick": args.quick, "rows": rows})
    if tmp:
        tmp.cleanup()


if __name__ == "__main__":
    main()
