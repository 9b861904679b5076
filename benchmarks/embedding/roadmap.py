"""Large roadmaps with the embedding: `EmbeddingIndex` (a kd-tree over E) against the cache's pass.

    python -m benchmarks.embedding.roadmap [--robot panda] [--sizes 10000,100000,1000000]
        [--scene bookshelf] [--edges-up-to 100000] [--queries 100] [--k 10] [--out DIR]
        [--json]

For n states of ``--robot`` (uniform ones, or with ``--scene`` the valid states of that
generated scene: a multi-query roadmap's vertices), then the k nearest under the
embedding's SV′ = a(q) + a(x) + ‖E(q) − E(x)‖ of random query states, two ways:

- brute force: ``EmbeddingDistance.node_distances`` over the cached states and
  ``argpartition`` (what a growing planner does);
- ``EmbeddingIndex.nearest``: scipy's ``cKDTree`` over the vectors E, asked for k′ = 4k
  neighbours by ‖ΔE‖, re-ranked by a(x) + ‖ΔE‖, k′ doubled until no state left out can
  beat the k-th: the exact k nearest.

With ``--scene``, the roadmap is built as a multi-query roadmap is: valid states drawn
by rejection with the scene's collision checker, φ of all of them, the kd-tree, and, for
n up to ``--edges-up-to``, every state's k nearest others (``EmbeddingIndex.neighbours``:
the roadmap's edges, unchecked, as Lazy PRM keeps them); the index is saved to
``--out``/roadmap-N.npz and loaded back before it is queried.

Reports per n: sampling (s, and the share of draws valid), φ (µs per state), kd-tree build
(s), edges (s), save and load (s) and the file's size, and the median query time of each
way (µs; φ of the query state included), with the mean k′ the kd-tree needed and the share
of queries whose two answers agree. BLAS on one thread, as inside a planner's solve.
"""

from __future__ import annotations

import json
import os
import tempfile
import time

import numpy as np

from benchmarks.common import argument_parser, markdown_head, print_json
from sv_planning import load_robot
from sv_planning.learn.checkpoint import load_pretrained
from sv_planning.planning import EmbeddingDistance, EmbeddingIndex, Tree
from sv_planning.planning.collision import CollisionChecker
from sv_planning.planning.generators import generate_scene
from sv_planning.planning.planner import blas_threads


def valid_states(robot, scene, n: int, rng: np.random.Generator) -> tuple[np.ndarray, float]:
    """``n`` valid states of ``scene`` by rejection, and the share of draws that were valid."""
    checker = CollisionChecker(robot, scene)
    found, drawn = [], 0
    total = 0
    while total < n:
        batch = robot.sample_uniform(min(50_000, 2 * (n - total) + 100), rng)
        ok = checker.valid(batch)
        drawn += len(batch)
        found.append(batch[ok])
        total += int(ok.sum())
    return np.concatenate(found)[:n], total / drawn


def run(robot_name: str, n: int, queries: int, k: int, scene_name: str | None,
        edges_up_to: int, out: str, seed: int = 0) -> dict:  # fmt: skip
    robot = load_robot(robot_name)
    model = load_pretrained(robot, "embed")
    rng = np.random.default_rng(seed)
    row: dict = {"n": n}
    if scene_name:
        scene, _ = generate_scene(robot, scene_name, seed=seed)
        t = time.perf_counter()
        states, share = valid_states(robot, scene, n, rng)
        row["sample_s"], row["valid_share"] = time.perf_counter() - t, share
        Q, _ = valid_states(robot, scene, queries, rng)
    else:
        states = robot.sample_uniform(n, rng)
        Q = robot.sample_uniform(queries, rng)
    with blas_threads(1):
        t = time.perf_counter()
        E, a = model.phi(states)
        row["fill_us_per_state"] = (time.perf_counter() - t) / n * 1e6
        t = time.perf_counter()
        index = EmbeddingIndex(model, states, _phi=(E, a))
        row["kdtree_build_s"] = time.perf_counter() - t
        if scene_name:
            if n <= edges_up_to:
                t = time.perf_counter()
                edges, _ = index.neighbours(k)
                row["edges_s"] = time.perf_counter() - t
                row["edges"] = int(edges.size)
            path = os.path.join(out, f"roadmap-{n}.npz")
            t = time.perf_counter()
            index.save(path)
            row["save_s"] = time.perf_counter() - t
            row["file_mb"] = os.path.getsize(path) / 1e6
            t = time.perf_counter()
            index = EmbeddingIndex.load(path, model)
            row["load_s"] = time.perf_counter() - t
            os.remove(path)
        tree = Tree(robot.dof, capacity=n)
        tree._q[:n] = states  # fill the array at once; what `add` would store
        tree.n = n
        metric = EmbeddingDistance(model)
        metric.node_distances(Q[0], tree)  # fills the cache: φ of every node
        brute_t, kd_t, kks, agree = [], [], [], 0
        for q in Q:
            t = time.perf_counter()
            d = metric.node_distances(q, tree)
            brute = np.argpartition(d, k - 1)[:k]
            brute_t.append(time.perf_counter() - t)
            t = time.perf_counter()
            got, _ = index.nearest(q, k, method="kdtree")
            kd_t.append(time.perf_counter() - t)
            e, aq = model.phi(q[None])
            kks.append(int(index._search(e, aq.astype(np.float64), q[None], k, 1)[2][0]))
            agree += set(got.tolist()) == set(brute.tolist())
    row.update({
        "brute_query_us": float(np.median(brute_t) * 1e6),
        "kdtree_query_us": float(np.median(kd_t) * 1e6),
        "kdtree_mean_k": float(np.mean(kks)),
        "agree": agree / len(Q),
    })  # fmt: skip
    return row


def main() -> None:
    p = argument_parser(__doc__)
    p.add_argument("--robot", default="panda")
    p.add_argument("--sizes", default="10000,100000,1000000")
    p.add_argument("--scene", default=None, help="a generated scene: its valid states")
    p.add_argument("--edges-up-to", type=int, default=100_000)
    p.add_argument("--queries", type=int, default=100)
    p.add_argument("--k", type=int, default=10)
    p.add_argument("--out", default=None, help="folder for the saved index (a temp dir)")
    args = p.parse_args()
    out = args.out or tempfile.mkdtemp(prefix="sv-roadmap-")
    os.makedirs(out, exist_ok=True)
    rows = []
    for n in args.sizes.split(","):
        rows.append(
            run(args.robot, int(n), args.queries, args.k, args.scene, args.edges_up_to, out)
        )
        print(json.dumps(rows[-1]), flush=True)
    where = f"valid states of {args.scene}" if args.scene else "uniform states"
    print(f"{args.robot}, {where}: k = {args.k} nearest under the embedding's SV′, "
          f"{args.queries} queries")  # fmt: skip
    cols = ["n", "sample s (valid share)", "φ µs/state", "kd-tree build s", "edges s",
            "save / load s (MB)", "brute-force query µs", "kd-tree query µs", "mean k′",
            "same answer"]  # fmt: skip
    print(markdown_head(*cols))
    for r in rows:
        sample = f"{r['sample_s']:.1f} ({r['valid_share']:.2f})" if "sample_s" in r else "–"
        edges = f"{r['edges_s']:.1f}" if "edges_s" in r else "–"
        files = (f"{r['save_s']:.2f} / {r['load_s']:.2f} ({r['file_mb']:.0f})"
                 if "save_s" in r else "–")  # fmt: skip
        print(
            f"| {r['n']} | {sample} | {r['fill_us_per_state']:.2f} | {r['kdtree_build_s']:.2f} "
            f"| {edges} | {files} | {r['brute_query_us']:.0f} | {r['kdtree_query_us']:.0f} "
            f"| {r['kdtree_mean_k']:.0f} | {r['agree']:.2f} |"
        )
    print_json(args, {"robot": args.robot, "scene": args.scene, "k": args.k, "rows": rows})


if __name__ == "__main__":
    main()
