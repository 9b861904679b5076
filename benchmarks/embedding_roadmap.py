"""Large roadmaps with the embedding: a kd-tree over E against the cache's brute-force pass.

    python benchmarks/embedding_roadmap.py [--robot panda] [--sizes 10000,100000,1000000]
        [--queries 100] [--k 10] [--json]

For n uniform states of ``--robot``: φ of all of them (batched, BLAS on one thread), then
the k nearest under the embedding's SV′ = a(q) + a(x) + ‖E(q) − E(x)‖ of random query
states, two ways:

- brute force: ``EmbeddingDistance.node_distances`` over the cached states and
  ``argpartition`` (what a planner does);
- kd-tree: scipy's ``cKDTree`` over the vectors E, asked for k′ = 4k neighbours by
  ‖ΔE‖; the candidates are re-ranked by a(x) + ‖ΔE‖, and k′ doubles until the k-th best
  score is at most the k′-th distance plus the smallest a (so no state left out can
  beat it): exact k nearest.

Reports the cache fill (µs per state), the kd-tree's build time, and the median query
time of each (µs; φ of the query state included), with the mean k′ the kd-tree needed
and the share of queries whose two answers agree.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
from scipy.spatial import cKDTree

from sv_planning.learn.checkpoint import load_pretrained
from sv_planning.planning import EmbeddingDistance, Tree
from sv_planning.planning.planner import blas_threads


def kd_nearest(kd: cKDTree, E: np.ndarray, a: np.ndarray, a_min: float, e, k: int):
    """Indices of the k states of least a(x) + ‖E(x) − e‖, and the k′ it took."""
    kk = min(4 * k, len(E))
    while True:
        d, idx = kd.query(e, k=kk)
        score = a[idx] + d
        best = np.argpartition(score, k - 1)[:k]
        if kk == len(E) or score[best].max() <= d[-1] + a_min:
            return idx[best], kk
        kk = min(2 * kk, len(E))


def run(robot: str, n: int, queries: int, k: int, seed: int = 0) -> dict:
    model = load_pretrained(robot, "embed")
    rng = np.random.default_rng(seed)
    dof = len(model.lower)
    states = rng.uniform(model.lower, model.upper, size=(n, dof))
    Q = rng.uniform(model.lower, model.upper, size=(queries, dof))
    tree = Tree(dof, capacity=n)
    tree._q[:n] = states  # fill the array at once; what `add` would store
    tree.n = n
    metric = EmbeddingDistance(model)
    with blas_threads(1):
        t = time.perf_counter()
        metric.node_distances(Q[0], tree)
        fill = time.perf_counter() - t
        cache = metric.cache(tree)
        E = cache.vectors  # E - o: distances are the same
        a = cache.a.astype(np.float64)
        t = time.perf_counter()
        kd = cKDTree(E)
        build = time.perf_counter() - t
        a_min = float(a.min())
        brute_t, kd_t, kks, agree = [], [], [], 0
        for q in Q:
            t = time.perf_counter()
            d = metric.node_distances(q, tree)
            brute = np.argpartition(d, k - 1)[:k]
            brute_t.append(time.perf_counter() - t)
            t = time.perf_counter()
            e, _ = model.embed(q)
            got, kk = kd_nearest(kd, E, a, a_min, e[0] - cache.origin, k)
            kd_t.append(time.perf_counter() - t)
            kks.append(kk)
            agree += set(got.tolist()) == set(brute.tolist())
    return {
        "n": n,
        "fill_us_per_state": fill / n * 1e6,
        "kdtree_build_s": build,
        "brute_query_us": float(np.median(brute_t) * 1e6),
        "kdtree_query_us": float(np.median(kd_t) * 1e6),
        "kdtree_mean_k": float(np.mean(kks)),
        "agree": agree / len(Q),
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robot", default="panda")
    p.add_argument("--sizes", default="10000,100000,1000000")
    p.add_argument("--queries", type=int, default=100)
    p.add_argument("--k", type=int, default=10)
    p.add_argument("--json", action="store_true")
    args = p.parse_args()
    rows = [run(args.robot, int(n), args.queries, args.k) for n in args.sizes.split(",")]
    print(f"{args.robot}: k = {args.k} nearest under the embedding's SV′, {args.queries} queries")
    print(
        "| n | φ fill µs/state | kd-tree build s | brute-force query µs | kd-tree query µs "
        "| kd-tree mean k′ | same answer |"
    )
    print("|---" * 7 + "|")
    for r in rows:
        print(
            f"| {r['n']} | {r['fill_us_per_state']:.2f} | {r['kdtree_build_s']:.2f} "
            f"| {r['brute_query_us']:.0f} | {r['kdtree_query_us']:.0f} "
            f"| {r['kdtree_mean_k']:.0f} | {r['agree']:.2f} |"
        )
    if args.json:
        print(json.dumps({"robot": args.robot, "k": args.k, "rows": rows}))


if __name__ == "__main__":
    main()
