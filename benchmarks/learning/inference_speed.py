"""Inference speed of SV′: single-pair latency and batched throughput.

    python -m benchmarks.learning.inference_speed [--robot panda] [--quick] [--json] [--device cpu]

For the paper-size network (1024-512-256), the small planning network and its one-order
twin (``fast1``: the same 128-128 evaluated in one order of the pair), measured on the
pretrained checkpoints in models/ when present (otherwise on freshly initialised networks
of the same shape: speed does not depend on the weights), with Euclidean distance measured
in the same run as the yardstick. Single-pair latency is the median of many calls of
``SVModel.predict``, each on a new pair (as a planner asks: the same pair over and over
lets the CPU's branch predictor learn which activations are zero, and reads 20-40 % too
fast); a 64-query is one configuration against 64 new ones (what the prefiltered metric
asks per nearest-neighbour query); throughput is pairs per second for batches of 100 000.
Set the number of threads with --threads (default: torch's default, all cores). The last
column is how much serving the later layers' weights as float16 (NumpyMLP) moves the
predictions from the float32 torch network's, in %, mean and max over the batch; the one
before it how far apart the two orders of a pair are, mean over the batch (0 for the
symmetric networks).
"""

from __future__ import annotations

import os
import time

import numpy as np
import torch

import sv_planning as sv
from benchmarks.common import argument_parser, print_json
from sv_planning.learn.checkpoint import CheckpointError, SVModel, load_pretrained
from sv_planning.learn.model import Architecture, Normalization, SVNet
from sv_planning.learn.train import DEFAULT, FAST, FAST_ONE_ORDER
from sv_planning.planning.planner import blas_threads

#: States of the grown tree (--quick: 200).
TREE = 2000


def _model(robot, variant, config):
    try:
        return load_pretrained(robot.name, variant), "pretrained"
    except CheckpointError:
        c = config
        arch = Architecture(robot.dof, c.hidden, c.features, c.symmetric, c.target)
        net = SVNet(arch, Normalization(robot.lower, robot.upper, -1.5, 0.5))
        meta = {
            "robot": {
                "name": robot.name,
                "dof": robot.dof,
                "lower": robot.lower.tolist(),
                "upper": robot.upper.tolist(),
            }
        }
        return SVModel(net, meta), "untrained (same shape)"


def _latency(fn, a, b):
    """Median seconds of ``fn(a[i], b[i])`` over the (new) inputs ``a[i]``, ``b[i]``."""
    for i in range(min(50, len(a))):
        fn(a[i], b[i])
    times = np.empty(len(a))
    for i in range(len(a)):
        t0 = time.perf_counter()
        fn(a[i], b[i])
        times[i] = time.perf_counter() - t0
    return float(np.median(times))


def _growing(fn, queries, states):
    """Mean seconds of ``fn(queries[i], states[: i + 1])`` over i, with one BLAS thread."""
    with blas_threads(1):
        fn(queries[0], states[:1])
        t0 = time.perf_counter()
        for i in range(len(states)):
            fn(queries[i], states[: i + 1])
        return (time.perf_counter() - t0) / len(states)


def _throughput(fn, a, b, repeats=3):
    fn(a, b)
    best = min(_timed(fn, a, b) for _ in range(repeats))
    return len(a) / best


def _timed(fn, a, b):
    t0 = time.perf_counter()
    fn(a, b)
    return time.perf_counter() - t0


def euclid(a, b):
    return np.linalg.norm(b - a, axis=-1)


def main():
    p = argument_parser(__doc__, quick="a smoke run")
    p.add_argument("--robot", default="panda")
    p.add_argument("--device", default="cpu", help="cpu, or cuda for the torch path")
    p.add_argument("--threads", type=int, default=None)
    args = p.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    robot = sv.load_robot(args.robot)
    rng = np.random.default_rng(0)
    batch = 10_000 if args.quick else 100_000
    repeats = 200 if args.quick else 2000
    # a new pair for every call, and a new query with 64 new candidates for every 64-query
    a1 = robot.sample_uniform(repeats, rng)[:, None]
    b1 = robot.sample_uniform(repeats, rng)[:, None]
    q64 = robot.sample_uniform(repeats, rng)
    c64 = robot.sample_uniform(repeats * 64, rng).reshape(repeats, 64, robot.dof)
    tree = robot.sample_uniform(200 if args.quick else TREE, rng)
    tree_q = robot.sample_uniform(len(tree), rng)
    ab, bb = robot.sample_uniform(batch, rng), robot.sample_uniform(batch, rng)

    recipes = (("default", DEFAULT), ("fast", FAST), ("fast1", FAST_ONE_ORDER))
    models = {v: _model(robot, v, config) for v, config in recipes}
    # first, as in a planner's process: no large batch has run yet
    trees = {v: _growing(models[v][0].predict, tree_q, tree) * 1e6 for v in ("fast", "fast1")}
    rows = {
        "euclidean": {
            "single_us": _latency(euclid, a1, b1) * 1e6,
            "query64_us": _latency(euclid, q64[:, None], c64) * 1e6,
            "tree_query_us": _growing(lambda q, c: euclid(q[None], c), tree_q, tree) * 1e6,
            "pairs_per_s": _throughput(euclid, ab, bb),
        }
    }
    for variant, (model, source) in models.items():
        entry = {
            "source": source,
            "hidden": list(model.net.arch.hidden),
            "parameters": model.net.parameter_count(),
            "single_us": _latency(model.predict, a1, b1) * 1e6,
            "query64_us": _latency(model.predict, q64, c64) * 1e6,
            "pairs_per_s": _throughput(model.predict, ab, bb),
        }
        if variant in trees:
            entry["tree_query_us"] = trees[variant]
        # what serving the later layers' weights as float16 does to the predictions
        served = model.predict(ab, bb)
        with torch.no_grad():
            exact = model.predict_torch(torch.tensor(ab).float(), torch.tensor(bb).float())
            exact = exact.double().numpy()
        change = np.abs(served - exact) / exact
        entry["float16_change_mean"] = float(change.mean())
        entry["float16_change_max"] = float(change.max())
        # how far apart the two orders of a pair are (0 for a symmetric network)
        swapped = model.predict(bb, ab)
        entry["order_gap_mean"] = float(np.mean(np.abs(served - swapped) / served))
        if args.device != "cpu":
            dev = torch.device(args.device)
            model.net.to(dev)
            ta = torch.tensor(ab, dtype=torch.float32, device=dev)
            tb = torch.tensor(bb, dtype=torch.float32, device=dev)

            def run(x, y, model=model, dev=dev):
                model.predict_torch(x, y)
                if dev.type == "cuda":
                    torch.cuda.synchronize()

            entry[f"pairs_per_s_{args.device}"] = _throughput(run, ta, tb)
        rows[variant] = entry
    eu = rows["euclidean"]["single_us"]
    print(
        f"SV′ inference for {robot.name}, {torch.get_num_threads()} torch threads, "
        f"{os.cpu_count()} cores; batch {batch}"
    )
    print(
        f"{'metric':10} {'hidden':16} {'params':>8} {'single µs':>10} {'× Euclid':>9} "
        f"{'64-query µs':>12} {'tree µs':>8} {'pairs/s':>12} {'orders Δ %':>10} "
        f"{'float16 Δ mean/max %':>21}"
    )
    for name, r in rows.items():
        hidden = "-".join(map(str, r.get("hidden", []))) or "-"
        change = (
            f"{100 * r['float16_change_mean']:.4f}/{100 * r['float16_change_max']:.4f}"
            if "float16_change_mean" in r
            else "-"
        )
        tree = f"{r['tree_query_us']:8.0f}" if "tree_query_us" in r else f"{'-':>8}"
        gap = f"{100 * r['order_gap_mean']:10.2f}" if "order_gap_mean" in r else f"{'-':>10}"
        print(
            f"{name:10} {hidden:16} {r.get('parameters', 0):8d} {r['single_us']:10.1f} "
            f"{r['single_us'] / eu:9.1f} {r['query64_us']:12.1f} {tree} "
            f"{r['pairs_per_s']:12.3g} {gap} {change:>21}"
        )
    print_json(args, {"robot": robot.name, "batch": batch, "rows": rows})


if __name__ == "__main__":
    main()
