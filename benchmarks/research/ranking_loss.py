"""Does a ranking term on short motions raise the network's neighbour recall where planners look?

    python -m benchmarks.research.ranking_loss --data data/panda [--rank-data data/panda/rank-train]
        [--weights 0,1,3] [--epochs 100] [--hidden 128,128] [--threads 2] [--quick] [--json]

The planners ask SV′ which of a node's neighbours is nearest, so the order of SV′ among
short motions from one configuration matters more than its absolute error; the small
networks' recall@10 is lowest there (0.62 for the Panda's). This script trains the small
network (the ``fast`` recipe) on DATA/train, and on the groups of short motions of the
ranking set (labeled with ``--group-size``; by default DATA/rank-train):

- ``squared error only``: the ranking set's rows joined to the training rows;
- ``ranking term, weight W``: the same rows, plus the ranking term on the ranking set's
  groups (:class:`~sv_planning.learn.train.RankingSet`), for each W in ``--weights``
  above 0. So the ranking term is the only difference, not more short motions.

Scores, on held-out sets: mean relative error on DATA/test-uniform and DATA/test-short;
neighbour recall@10 among 200 candidates on DATA/recall-uniform and DATA/recall-short.
Each network is served as the planners serve it (``NumpyMLP``).
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
import torch

from benchmarks.common import argument_parser, print_json
from sv_planning import load_robot
from sv_planning.learn.dataset import load_dataset
from sv_planning.learn.metrics import neighbour_recall, regression_metrics
from sv_planning.learn.model import NumpyMLP
from sv_planning.learn.train import FAST, RankingSet, train


def main() -> None:
    p = argument_parser(__doc__, quick="5 000 rows, 3 epochs")
    p.add_argument("--data", required=True, help="folder with train/, test-*/ and recall-*/")
    p.add_argument("--rank-data", default=None, help="grouped short motions (DATA/rank-train)")
    p.add_argument("--weights", default="0,1,3", help="ranking-term weights; 0: squared error")
    p.add_argument("--epochs", type=int, default=100)
    p.add_argument("--hidden", default="128,128")
    p.add_argument("--threads", type=int, default=None)
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    tr = load_dataset(f"{args.data}/train")
    rank_ds = load_dataset(args.rank_data or f"{args.data}/rank-train")
    ranking = RankingSet.from_dataset(rank_ds)
    held = {
        n: load_dataset(f"{args.data}/{n}")
        for n in ("test-uniform", "test-short", "recall-uniform", "recall-short")
    }
    robot = load_robot(tr.robot_spec.without_hash())
    lower = np.array(tr.manifest["robot"]["lower"])
    upper = np.array(tr.manifest["robot"]["upper"])
    rows = 5000 if args.quick else len(tr)
    epochs = 3 if args.quick else args.epochs
    base = replace(
        FAST, hidden=tuple(int(h) for h in args.hidden.split(",")), epochs=epochs, seed=args.seed
    )
    print(
        f"{robot.name}: {rows} training rows and the ranking set's {len(rank_ds)}; its "
        f"{len(rank_ds) // ranking.size} "
        f"groups of {ranking.size}, {epochs} epochs, hidden {base.hidden}",
        flush=True,
    )
    results = {}
    # every variant fits the same rows by squared error (the ranking set's too), so the
    # ranking term is the only difference
    q1 = np.concatenate([tr.q1[:rows], ranking.q1])
    q2 = np.concatenate([tr.q2[:rows], ranking.q2])
    sv = np.concatenate([tr.sv[:rows], ranking.sv])
    for weight in (float(w) for w in args.weights.split(",")):
        name = f"ranking term, weight {weight:g}" if weight else "squared error only"
        config = replace(base, rank_weight=weight)
        t0 = time.perf_counter()
        res = train(
            q1, q2, sv, lower, upper, config, progress=False,
            periodic=robot.revolute_coordinates, invariant=robot.shift_invariant,
            ranking=ranking if weight else None,
        )  # fmt: skip
        f = NumpyMLP.from_net(res.net)
        r = {"seconds": time.perf_counter() - t0, "best_epoch": res.best_epoch}
        for n, ds in held.items():
            pred = f(ds.q1, ds.q2)
            if n.startswith("recall"):
                r[n] = neighbour_recall(ds.sv, pred, int(ds.manifest["spec"]["group_size"]))
            else:
                r[n] = regression_metrics(ds.sv, pred)["mre"]
        results[name] = r
        print(
            f"{name:26} MRE uniform {100 * r['test-uniform']:5.2f} %  short "
            f"{100 * r['test-short']:5.2f} %  recall@10 uniform {r['recall-uniform']:.3f}  "
            f"short {r['recall-short']:.3f}  best epoch {r['best_epoch']:3d}  "
            f"{r['seconds']:6.1f} s",
            flush=True,
        )
    print_json(args, {"robot": robot.name, "settings": vars(args), "results": results})


if __name__ == "__main__":
    main()
