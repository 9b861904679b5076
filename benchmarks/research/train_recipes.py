"""Which training recipe learns SV best? Each variant trained and scored the same way.

    python -m benchmarks.research.train_recipes --data data/lshape [--rows 50000] [--epochs 40]
        [--hidden 128,128] [--quick] [--json]

Variants change one thing at a time from the default recipe (midpoint/difference inputs,
symmetric network, log target, AdamW with a cosine schedule, early stopping), plus the
paper's recipe at the same epoch budget. Scores: mean relative error on held-out uniform
and short motions (DATA/test-uniform, DATA/test-short), and training time.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
import torch

from benchmarks.common import argument_parser, print_json
from sv_planning import load_robot
from sv_planning.learn.dataset import load_dataset
from sv_planning.learn.metrics import regression_metrics
from sv_planning.learn.model import NumpyMLP
from sv_planning.learn.train import DEFAULT, PAPER, train


def variants(base):
    return {
        "default": base,
        "trig features": replace(base, features="trig"),
        "path features": replace(base, features="path"),
        "pair inputs": replace(base, features="pair"),
        "not symmetric": replace(base, symmetric=False),
        "linear target": replace(base, target="linear"),
        "constant lr": replace(base, schedule="constant"),
        "sgd 0.1 (paper optimizer)": replace(base, optimizer="sgd", lr=0.1, schedule="constant"),
        "paper recipe": replace(PAPER, hidden=base.hidden, epochs=base.epochs),
    }


def main():
    p = argument_parser(__doc__, quick="2 000 rows, 3 epochs")
    p.add_argument("--data", required=True, help="folder with train/, test-uniform/, test-short/")
    p.add_argument("--rows", type=int, default=50000)
    p.add_argument("--epochs", type=int, default=40)
    p.add_argument("--hidden", default="128,128")
    p.add_argument("--batch", type=int, default=None, help="batch size (default: the recipe's)")
    p.add_argument("--lr", type=float, default=None, help="learning rate (default: the recipe's)")
    p.add_argument("--threads", type=int, default=None)
    p.add_argument("--only", default=None, help="comma-separated variant names")
    p.add_argument(
        "--no-invariance",
        action="store_true",
        help="keep the midpoint of shift-invariant coordinates as inputs",
    )
    args = p.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    rows, epochs = (2000, 3) if args.quick else (args.rows, args.epochs)
    hidden = tuple(int(h) for h in args.hidden.split(","))
    tr = load_dataset(f"{args.data}/train")
    tests = {n: load_dataset(f"{args.data}/test-{n}") for n in ("uniform", "short")}
    robot = load_robot(tr.robot_spec.without_hash())
    invariant = () if args.no_invariance else robot.shift_invariant
    lower = np.array(tr.manifest["robot"]["lower"])
    upper = np.array(tr.manifest["robot"]["upper"])
    base = replace(DEFAULT, hidden=hidden, epochs=epochs, patience=max(5, epochs // 4))
    if args.batch:
        base = replace(base, batch_size=args.batch)
    if args.lr:
        base = replace(base, lr=args.lr)
    chosen = variants(base)
    if args.only:
        chosen = {k: v for k, v in chosen.items() if k in args.only.split(",")}
    results = {}
    for name, cfg in chosen.items():
        t0 = time.perf_counter()
        res = train(
            tr.q1[:rows],
            tr.q2[:rows],
            tr.sv[:rows],
            lower,
            upper,
            cfg,
            progress=False,
            periodic=robot.revolute_coordinates,
            invariant=invariant,
        )
        f = NumpyMLP.from_net(res.net)
        scores = {n: regression_metrics(t.sv, f(t.q1, t.q2)) for n, t in tests.items()}
        results[name] = {
            "uniform_mre": scores["uniform"]["mre"],
            "short_mre": scores["short"]["mre"],
            "uniform_r2": scores["uniform"]["r2"],
            "best_epoch": res.best_epoch,
            "seconds": time.perf_counter() - t0,
        }
        r = results[name]
        print(
            f"{name:28} uniform MRE {100 * r['uniform_mre']:6.2f} %  short MRE "
            f"{100 * r['short_mre']:6.2f} %  R² {r['uniform_r2']:.4f}  best epoch "
            f"{r['best_epoch']:3d}  {r['seconds']:6.1f} s",
            flush=True,
        )
    robot_name = tr.manifest["robot"]["name"]
    report = {"robot": robot_name, "rows": rows, "epochs": epochs, "hidden": list(hidden),
              "results": results}  # fmt: skip
    print_json(args, report)


if __name__ == "__main__":
    main()
