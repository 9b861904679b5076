"""The hierarchical metric: how the prefilter width trades neighbour recall for speed.

    python -m benchmarks.planning.prefilter_width [--robot panda] [--data data/panda] [--quick]
        [--json]

Recall: DATA/recall-uniform and DATA/recall-short hold queries with 200 labeled candidates
each; recall@10 is the share of each query's 10 truly nearest candidates (by SV) found
among the metric's 10 nearest. Speed: microseconds per one-against-n query for roadmaps of
n random states, for Euclidean distance, the full network (models/ROBOT/fast) and the
prefiltered network at each width.
"""

from __future__ import annotations

import time

import numpy as np

from benchmarks.common import argument_parser, print_json
from sv_planning import load_robot
from sv_planning.learn.checkpoint import load_pretrained
from sv_planning.learn.dataset import load_dataset
from sv_planning.learn.metrics import neighbour_recall
from sv_planning.planning import EuclideanDistance, PrefilterDistance, SVDistance


def _recall(metric, ds, group):
    scores = []
    for g in range(len(ds) // group):
        rows = slice(g * group, (g + 1) * group)
        scores.append(metric.distances(ds.q1[rows][0], ds.q2[rows]))
    return neighbour_recall(ds.sv, np.concatenate(scores), group)


def _us_per_query(metric, robot, n, repeats, rng):
    Q = robot.sample_uniform(n, rng)
    q = robot.sample_uniform(repeats, rng)
    metric.distances(q[0], Q)
    t0 = time.perf_counter()
    for x in q:
        metric.distances(x, Q)
    return (time.perf_counter() - t0) / repeats * 1e6


def main():
    p = argument_parser(__doc__, quick="a smoke run")
    p.add_argument("--robot", default="panda")
    p.add_argument("--data", default=None, help="folder with recall-uniform/ and recall-short/")
    p.add_argument("--variant", default="fast")
    args = p.parse_args()
    robot = load_robot(args.robot)
    model = load_pretrained(args.robot, args.variant)
    data = args.data or f"data/{args.robot}"
    sets = {n: load_dataset(f"{data}/recall-{n}") for n in ("uniform", "short")}
    fit = load_dataset(f"{data}/train")
    labels = (fit.q1[:20000], fit.q2[:20000], fit.sv[:20000])
    widths = (10, 20, 50, 100) if not args.quick else (10, 50)
    sizes = (200, 1000, 5000) if not args.quick else (200, 1000)
    repeats = 20 if args.quick else 200
    metrics = {"euclidean": EuclideanDistance(robot), "network": SVDistance(model, robot)}
    for w in widths:
        metrics[f"prefilter w={w}"] = PrefilterDistance(model, width=w, labels=labels, robot=robot)
    rng = np.random.default_rng(0)
    rows = {}
    for name, m in metrics.items():
        group = int(sets["uniform"].manifest["spec"]["group_size"])
        row = {f"recall_{k}": _recall(m, ds, group) for k, ds in sets.items()}
        row.update({f"us_n{n}": _us_per_query(m, robot, n, repeats, rng) for n in sizes})
        rows[name] = row
    print(
        f"{robot.name}: recall@10 over {len(sets['uniform']) // group} queries x {group} "
        f"candidates; µs per query against n states ({args.variant} network)"
    )
    head = "".join(f"{'n=' + str(n):>10}" for n in sizes)
    print(f"{'metric':18} {'uniform':>8} {'short':>8}{head}")
    for name, r in rows.items():
        times = "".join(f"{r[f'us_n{n}']:10.1f}" for n in sizes)
        print(f"{name:18} {r['recall_uniform']:8.3f} {r['recall_short']:8.3f}{times}")
    print_json(args, {"robot": robot.name, "variant": args.variant, "rows": rows})


if __name__ == "__main__":
    main()
