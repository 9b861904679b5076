"""The accuracy table of docs/learning.md: every pretrained checkpoint on held-out motions.

    python benchmarks/accuracy.py [--robots lshape,iiwa14,panda] [--data data] [--quick]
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

import argparse
import json
import tempfile
from pathlib import Path

from sv_planning.learn.checkpoint import CheckpointError, load_pretrained
from sv_planning.learn.dataset import DatasetSpec, build_dataset, load_dataset
from sv_planning.learn.evaluate import evaluate

#: name: (pairs, seed, local fraction, group size, shard size), as scripts/make_datasets.sh
SETS = {
    "uniform": ("test-uniform", 10_000, 2, 0.0, 1, 1000),
    "short": ("test-short", 5_000, 3, 1.0, 1, 1000),
    "recall-uniform": ("recall-uniform", 10_000, 4, 0.0, 200, 1000),
    "recall-short": ("recall-short", 10_000, 5, 1.0, 200, 1000),
}
QUICK = {"uniform": 200, "short": 200, "recall-uniform": 1000, "recall-short": 1000}


def _datasets(robot: str, root: Path, quick: bool) -> dict:
    out = {}
    for name, (folder, pairs, seed, local, group, shard) in SETS.items():
        spec = DatasetSpec(
            robot=robot,
            pairs=QUICK[name] if quick else pairs,
            seed=seed,
            local_fraction=local,
            shard_size=shard,
            group_size=group,
        )
        path = root / robot / folder
        build_dataset(spec, path, progress=True)  # labels what is missing, if anything
        out[name] = load_dataset(path)
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robots", default="lshape,iiwa14,panda")
    p.add_argument("--data", default="data", help="folder of the held-out sets")
    p.add_argument("--quick", action="store_true")
    p.add_argument("--json", action="store_true")
    args = p.parse_args()
    tmp = tempfile.TemporaryDirectory() if args.quick else None
    root = Path(tmp.name) if tmp else Path(args.data)
    rows = []
    for robot in args.robots.split(","):
        data = _datasets(robot, root, args.quick)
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
    if args.json:
        print(json.dumps({"quick": args.quick, "rows": rows}))
    if tmp:
        tmp.cleanup()


if __name__ == "__main__":
    main()
