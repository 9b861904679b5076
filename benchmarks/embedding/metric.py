"""The swept-volume embedding against the pairwise network and Euclidean distance.

    python -m benchmarks.embedding.metric [--robots lshape,iiwa14,panda] [--data data]
        [--sizes 1000,10000,100000] [--widths 10,15,20,30,40] [--embed CKPT] [--quick] [--json]

Per robot, on the held-out sets under ``--data``/ROBOT/ (test-uniform, test-short,
recall-uniform, recall-short, recall-uniform-large, recall-short-large, as
scripts/make_datasets.sh labels them; whichever rows are there): mean relative error, R²,
Spearman ρ and neighbour recall@10 (queries × 200 candidates, uniform and nearby: 50 queries
in recall-*, 500 in the L-shape's recall-*-large, 250 in the arms' recall-uniform-large) of
``models/ROBOT/embed`` beside the pairwise ``fast`` network and Euclidean C-space distance,
on the same rows and groups. On the group sets also the paired difference of the
embedding's recall and the fast network's (the mean of the per-query differences) with its
95 % bootstrap interval over queries: at 50 queries the interval is about ±0.03 wide, so
only the large sets can tell differences of a hundredth.

Then the query cost, BLAS on one thread as inside a planner's solve: a tree of n uniform
states (n in ``--sizes``), queried from a new random state each time through
``Metric.node_distances`` (what the planners call), for the embedding (φ of the query state
included, φ of the nodes cached beforehand) and for Euclidean distance over the same states;
the median of many calls, µs, their ratio, and the growth exponent between the two largest
sizes (time ∝ n^k). "add + query" is a planner's step: one node added since the last query
(its φ is computed in the same call as the query state's; the tree's append itself, the same
for every metric, is not timed, and the tree is cut back to n states after each step).
"planner query" is that step as a tree planner takes it, ``Metric.nearest_node`` (the
index of the nearest node; the embedding takes the ``argmin`` in the same C call, Euclidean
distance over ``node_distances``). ``phi per node`` is the cost of filling the cache.

Last, the prefilter: PrefilterDistance(fast, embedding=embed) at each width of
``--widths`` on the held-out recall groups (the embedding picks ``width`` candidates, the
pairwise network ranks them), beside the pairwise network's own recall over all 200.

``--embed`` scores an embedding checkpoint of the (one) robot in ``--robots`` in place of
``models/ROBOT/embed``. ``--quick`` labels small sets in a temporary folder (a smoke run)
and times fewer calls.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks.common import argument_parser, group_size, held_out, markdown_head, print_json
from sv_planning.learn.checkpoint import load_pretrained
from sv_planning.learn.metrics import (
    euclidean,
    neighbour_recall,
    paired_recall,
    regression_metrics,
)
from sv_planning.planning import EmbeddingDistance, EuclideanDistance, Tree
from sv_planning.planning.planner import blas_threads

#: The group sets of the held-out ones (:data:`benchmarks.common.HELD_OUT`), those the
#: prefilter's recall is measured on
GROUP_SETS = ("recall-uniform", "recall-short", "recall-uniform-large", "recall-short-large")


#: an embedding checkpoint to score in place of models/ROBOT/embed (``--embed``)
EMBED_PATH: str | None = None


def _embed(robot: str):
    """``--embed``'s checkpoint, made for ``robot``, or the pretrained embedding."""
    if EMBED_PATH is None:
        return load_pretrained(robot, "embed")
    from sv_planning import load_robot
    from sv_planning.learn.embed_model import EmbedModel

    return EmbedModel.load(EMBED_PATH, load_robot(robot))


def accuracy(robot: str, data: dict, models: dict | None = None) -> dict:
    """Metrics of the embedding, the fast network and Euclidean distance on ``data``.

    ``models``: ``{"embed": ..., "fast": ...}``, anything with ``predict(q1, q2)``; by
    default the pretrained ``embed`` and ``fast`` of ``robot``.
    """
    if models is None:
        models = {"embed": _embed(robot), "fast": load_pretrained(robot, "fast")}
    out: dict = {}
    for name, ds in data.items():
        eu = euclidean(ds.q1, ds.q2)
        group = group_size(ds)
        row = {"rows": len(ds)}
        preds = {key: model.predict(ds.q1, ds.q2) for key, model in models.items()}
        for key, pred in preds.items():
            if group > 1:
                row[key] = {"recall@10": neighbour_recall(ds.sv, pred, group)}
            else:
                m = regression_metrics(ds.sv, pred)
                row[key] = {k: m[k] for k in ("mre", "r2", "spearman")}
        if group > 1:
            row["euclidean"] = {"recall@10": neighbour_recall(ds.sv, eu, group)}
            row["embed - fast"] = paired_recall(ds.sv, preds["embed"], preds["fast"], group)
        else:
            row["euclidean"] = {"spearman": regression_metrics(ds.sv, eu)["spearman"]}
        out[name] = row
    return out


def torch_predict(net):
    """SV′ of a torch embedding network (a training result's ``net``), numpy in and out."""
    import torch

    net = net.eval()

    def predict(q1, q2):
        with torch.no_grad():
            t = lambda a: torch.as_tensor(np.asarray(a), dtype=torch.float32)  # noqa: E731
            return net(t(q1), t(q2)).double().numpy()

    return predict


def prefilter_recall(robot: str, data: dict, widths) -> dict:
    """Recall@10 of the embedding-prefiltered pairwise network at each width."""
    fast = load_pretrained(robot, "fast")
    emb = EmbeddingDistance(_embed(robot))
    out = {}
    for name in GROUP_SETS:
        if name not in data:
            continue
        ds = data[name]
        g = group_size(ds)
        full = fast.predict(ds.q1, ds.q2)
        row = {"fast": neighbour_recall(ds.sv, full, g)}
        first = emb.model.predict(ds.q1, ds.q2).reshape(-1, g)
        for w in widths:
            keep = np.argsort(first, axis=1, kind="stable")[:, :w]
            score = np.full(first.shape, np.inf)
            np.put_along_axis(score, keep, np.take_along_axis(full.reshape(-1, g), keep, 1), 1)
            row[f"width {w}"] = neighbour_recall(ds.sv, score.reshape(-1), g)
        out[name] = row
    return out


def _median_us(fn, calls: int) -> float:
    times = np.empty(calls)
    for i in range(calls):
        t = time.perf_counter()
        fn(i)
        times[i] = time.perf_counter() - t
    return float(np.median(times) * 1e6)


def _cost_at(model, n: int, calls: int, rng: np.random.Generator) -> dict:
    lower, upper = model.lower, model.upper
    dof = len(lower)
    states = rng.uniform(lower, upper, size=(n + calls, dof))
    queries = rng.uniform(lower, upper, size=(calls, dof))
    tree = Tree(dof, capacity=n + calls)
    for q in states[:n]:
        tree.add(q)
    emb, eu = EmbeddingDistance(model), EuclideanDistance(dof)
    t = time.perf_counter()
    emb.node_distances(queries[0], tree)  # fills the cache: φ of every node
    fill = (time.perf_counter() - t) / n * 1e6
    row = {
        "euclidean": _median_us(lambda i: eu.node_distances(queries[i], tree), calls),
        "embedding": _median_us(lambda i: emb.node_distances(queries[i], tree), calls),
        "euclidean planner query": _median_us(lambda i: eu.nearest_node(queries[i], tree), calls),
    }
    # a planner's step: a node was added (the tree's append is not timed, the same for every
    # metric), then the query: the new node's φ and the query state's in one call
    grow = EmbeddingDistance(model)
    grow.node_distances(queries[0], tree)

    def timed(fn, first: int, count: int) -> float:
        times = np.empty(count)
        for i in range(count):
            tree.add(states[n + first + i])
            t = time.perf_counter()
            fn(queries[first + i])
            times[i] = time.perf_counter() - t
            tree.n = n  # cut back, so that every step runs at n states
            grow.cache(tree).n = n
        return float(np.median(times) * 1e6)

    half = calls // 2
    row["add + query"] = timed(lambda q: grow.node_distances(q, tree), 0, half)
    row["planner query"] = timed(lambda q: grow.nearest_node(q, tree), half, calls - half)
    row["phi per node"] = fill
    row["ratio"] = row["embedding"] / row["euclidean"]
    return row


def query_cost(robot: str, sizes, quick: bool, seed: int = 0) -> dict:
    """Median µs of a nearest-neighbour query over n cached states (see the docstring)."""
    model = _embed(robot)
    rng = np.random.default_rng(seed)
    out: dict = {}
    with blas_threads(1):
        for n in sizes:
            calls = 50 if quick else (400 if n <= 10_000 else 100)
            out[n] = _cost_at(model, n, calls, rng)
    ns = sorted(k for k in out if isinstance(k, int))
    if len(ns) >= 2:
        a, b = ns[-2], ns[-1]
        for key in ("embedding", "euclidean"):
            out[f"growth {key}"] = float(np.log(out[b][key] / out[a][key]) / np.log(b / a))
    return out


def main() -> None:
    p = argument_parser(__doc__, quick="a smoke run")
    p.add_argument("--robots", default="lshape,iiwa14,panda")
    p.add_argument("--data", default="data", help="folder of the held-out sets")
    p.add_argument("--sizes", default="1000,10000,100000")
    p.add_argument("--widths", default="10,15,20,30,40")
    p.add_argument("--embed", help="an embedding checkpoint to score (one robot)")
    args = p.parse_args()
    global EMBED_PATH
    if args.embed:
        if "," in args.robots:
            p.error("--embed scores one robot's checkpoint: give one robot in --robots")
        EMBED_PATH = args.embed
    tmp = tempfile.TemporaryDirectory() if args.quick else None
    root = Path(tmp.name) if tmp else Path(args.data)
    sizes = [int(s) for s in args.sizes.split(",")]
    widths = [int(w) for w in args.widths.split(",")]
    report = {}
    for robot in args.robots.split(","):
        data = held_out(robot, root, label=args.quick, quick=args.quick)
        report[robot] = {
            "accuracy": accuracy(robot, data),
            "prefilter": prefilter_recall(robot, data, widths),
            "query_us": query_cost(robot, sizes, args.quick),
        }
    _print(report, sizes, widths)
    print_json(args, report, default=float)


def _print(report: dict, sizes, widths) -> None:
    print("accuracy on held-out motions (embed | fast | Euclidean)")
    print(markdown_head("robot", "set", "rows", "MRE embed", "MRE fast", "R² embed", "R² fast",
                        "ρ embed", "ρ fast", "ρ Euclidean", "recall@10 embed", "recall@10 fast",
                        "recall@10 Euclidean"))  # fmt: skip
    f = lambda x: "–" if x is None else f"{x:.3f}"  # noqa: E731
    pc = lambda x: "–" if x is None else f"{100 * x:.2f} %"  # noqa: E731
    for robot, r in report.items():
        for name, row in r["accuracy"].items():
            e, s, u = row["embed"], row["fast"], row["euclidean"]
            print(
                f"| {robot} | {name} | {row['rows']} | {pc(e.get('mre'))} | {pc(s.get('mre'))} "
                f"| {f(e.get('r2'))} | {f(s.get('r2'))} | {f(e.get('spearman'))} "
                f"| {f(s.get('spearman'))} | {f(u.get('spearman'))} | {f(e.get('recall@10'))} "
                f"| {f(s.get('recall@10'))} | {f(u.get('recall@10'))} |"
            )
    print("\nrecall@10 of the embedding minus the fast network's, same groups (95 % interval)")
    print(markdown_head("robot", "set", "queries", "embed − fast", "95 % interval",
                        "standard error"))  # fmt: skip
    for robot, r in report.items():
        for name, row in r["accuracy"].items():
            if "embed - fast" in row:
                d = row["embed - fast"]
                print(
                    f"| {robot} | {name} | {d['queries']} | {d['difference']:+.3f} "
                    f"| [{d['low']:+.3f}, {d['high']:+.3f}] | {d['se']:.3f} |"
                )
    print("\nquery µs over n cached states, BLAS on one thread (median)")
    print(markdown_head("robot", "n", "Euclidean", "embedding", "× Euclidean", "add + query",
                        "planner query", "Euclidean planner query", "φ per node"))  # fmt: skip
    for robot, r in report.items():
        q = r["query_us"]
        for n in sizes:
            row = q[n]
            print(
                f"| {robot} | {n} | {row['euclidean']:.1f} | {row['embedding']:.1f} "
                f"| {row['ratio']:.2f} | {row['add + query']:.1f} | {row['planner query']:.1f} "
                f"| {row['euclidean planner query']:.1f} | {row['phi per node']:.2f} |"
            )
        if "growth embedding" in q:
            print(
                f"| {robot} | growth n^k | k = {q['growth euclidean']:.2f} "
                f"| k = {q['growth embedding']:.2f} | | | | | |"
            )
    print("\nprefilter recall@10: embedding picks `width`, the fast network ranks them")
    print(markdown_head("robot", "set", "fast (all 200)", *(f"width {w}" for w in widths)))
    for robot, r in report.items():
        for name, row in r["prefilter"].items():
            cells = " | ".join(f"{row[f'width {w}']:.3f}" for w in widths)
            print(f"| {robot} | {name} | {row['fast']:.3f} | {cells} |")


if __name__ == "__main__":
    main()
