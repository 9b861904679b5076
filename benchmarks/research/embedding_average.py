"""Whether embeddings share their ranking error: recall@10 of networks and of their mean.

    python -m benchmarks.research.embedding_average --robot lshape --models CKPT,CKPT[,...]
        [--data data] [--json]

Each checkpoint (an embedding or pairwise network of the robot) is scored on the held-out
group sets of ``benchmarks.embedding.metric`` (``data/ROBOT/recall-*``, labeled by the
labeler), then the mean SV′ of every subset of two or more of them. Where the networks'
errors were independent, their mean would rank better than each; where they share them
(a bias of the form they have in common), the mean ranks like its members. The mean of
embeddings is itself of the embedding's form (a sum of per-state terms, norms and squared
norms of per-state differences), at the cost of every member's numbers per stored state.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np

from benchmarks.common import (
    argument_parser,
    group_sets,
    group_size,
    held_out,
    markdown_head,
    print_json,
)
from sv_planning.learn.checkpoint import load_checkpoint
from sv_planning.learn.metrics import neighbour_recall
from sv_planning.robots import load_robot


def main() -> None:
    p = argument_parser(__doc__)
    p.add_argument("--robot", default="lshape")
    p.add_argument("--models", required=True, help="comma-separated checkpoint folders")
    p.add_argument("--data", default="data", help="folder of the held-out sets")
    args = p.parse_args()
    paths = [m for m in args.models.split(",") if m]
    if len(paths) < 2:
        p.error("--models: at least two checkpoints")
    data = group_sets(held_out(args.robot, args.data))
    if not data:
        p.error(f"no held-out group sets under {Path(args.data) / args.robot}")
    robot = load_robot(args.robot)
    preds = {}
    for path in paths:
        model = load_checkpoint(path, robot)
        preds[path] = {n: model.predict(ds.q1, ds.q2) for n, ds in data.items()}
    rows = {}
    for r in range(1, len(paths) + 1):
        for members in itertools.combinations(paths, r):
            rows[" + ".join(members)] = {
                n: neighbour_recall(
                    ds.sv,
                    np.mean([preds[m][n] for m in members], 0),
                    group_size(ds),
                )
                for n, ds in data.items()
            }
    names = list(data)
    print(f"{args.robot}: recall@10 on the held-out group sets")
    print(markdown_head("networks", *names))
    for key, row in rows.items():
        print(f"| {key} | " + " | ".join(f"{row[n]:.3f}" for n in names) + " |")
    sizes = {n: len(ds) // group_size(ds) for n, ds in data.items()}
    print_json(args, {"robot": args.robot, "groups": sizes, "recall@10": rows})


if __name__ == "__main__":
    main()
