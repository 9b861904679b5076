"""The hierarchical metric: a cheap first stage picks candidates, then the network ranks.

For a query ``q`` against ``n`` states, the prefilter distance

    d_w(q, x) = sqrt(sum_i w_i (q_i - x_i)^2)

picks the ``width`` states closest to ``q``, and only those ``width`` pairs go through the
network; the rest get ``+inf``. The weights are fitted to SV labels (from the labeler, or
from the network itself when no labels are given) by non-negative least squares on

    (SV - b)^2 ≈ sum_i w_i Δ_i^2,

where ``b`` (the volume of a motion that does not move, about the robot's own volume) is
picked from a grid to maximise the rank correlation between ``d_w`` and SV.

With ``embedding=`` a learned swept-volume embedding is the first stage instead
(:class:`~sv_planning.planning.EmbeddingDistance`): its SV′ picks the ``width``
candidates, with φ cached per planner node, so the first stage costs about as much as the
weighted Euclidean one and ranks far closer to the network.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import nnls
from scipy.stats import spearmanr

from ..errors import MetricError
from ..robots import Robot
from .metric import EuclideanDistance, Metric, SVDistance

#: Default number of candidates the network ranks per query.
WIDTH = 64
#: ... when the embedding picks them (python -m benchmarks.embedding.metric measures it).
EMBED_WIDTH = 30


def fit_weights(q1, q2, sv) -> tuple[np.ndarray, float]:
    """Weights ``w`` (dof,) and offset ``b`` of the prefilter, fitted to labels.

    Args:
        q1: start configurations (n, dof).
        q2: end configurations (n, dof).
        sv: their swept volumes (n,), m³.

    Returns:
        ``(w, b)``: non-negative weights normalised to sum to ``dof``, and the offset.

    Raises:
        MetricError: shapes that do not match, fewer than ``2 * dof`` rows, non-finite labels.
    """
    a, b, y = np.asarray(q1, float), np.asarray(q2, float), np.asarray(sv, float).reshape(-1)
    if a.ndim != 2 or a.shape != b.shape or len(y) != len(a):
        raise MetricError(
            f"q1 {a.shape}, q2 {b.shape} and sv {y.shape} must be (n, dof), (n, dof), (n,)"
        )
    if len(y) < 2 * a.shape[1] or not np.isfinite(y).all() or not np.isfinite(a - b).all():
        raise MetricError(f"need at least {2 * a.shape[1]} finite labeled pairs, got {len(y)}")
    d2 = (b - a) ** 2
    best = None
    for frac in (0.0, 0.25, 0.5, 0.75, 0.9, 0.99):
        offset = frac * float(y.min())
        w, _ = nnls(d2, (y - offset) ** 2)
        if not w.any():
            continue
        rho = spearmanr(np.sqrt(d2 @ w), y).statistic
        if best is None or rho > best[0]:
            best = (rho, w, offset)
    if best is None:
        return np.ones(a.shape[1]), 0.0
    _, w, offset = best
    return w * (len(w) / w.sum()), float(offset)


def sample_pairs(
    lower, upper, n: int, rng: np.random.Generator, local_fraction: float = 0.5, scale=0.1
) -> tuple[np.ndarray, np.ndarray]:
    """Pairs for fitting: uniform ones, and a share of short motions (``scale`` of the range)."""
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    q1 = rng.uniform(lower, upper, size=(n, len(lower)))
    q2 = rng.uniform(lower, upper, size=(n, len(lower)))
    local = rng.random(n) < local_fraction
    step = rng.uniform(-1, 1, size=(int(local.sum()), len(lower))) * scale * (upper - lower)
    q2[local] = np.clip(q1[local] + step, lower, upper)
    return q1, q2


class PrefilterDistance(Metric):
    """SV′ ranked among the ``width`` nearest candidates of a fitted weighted Euclidean distance.

    Args:
        model: the :class:`~sv_planning.learn.SVModel`.
        width: candidates per query that the network ranks (the rest get ``+inf``).
        weights: prefilter weights (dof,); fitted when None.
        labels: ``(q1, q2, sv)`` to fit the weights to (e.g. a labeled dataset); when None,
            the weights are fitted to the network's own predictions on ``fit_pairs`` pairs.
        robot: if given, the model must have been trained for it.
        fit_pairs: pairs drawn for the self-fit.
        seed: seed of those pairs.
        embedding: an :class:`~sv_planning.learn.embed_model.EmbedModel` (or an
            :class:`~sv_planning.planning.EmbeddingDistance`) to use as the first stage in
            place of the weighted Euclidean distance; ``weights`` and ``labels`` are then
            not used.

    Attributes:
        prefilter: the first stage: the fitted :class:`EuclideanDistance`, or the
            :class:`~sv_planning.planning.EmbeddingDistance`.
        network: the :class:`SVDistance`.
    """

    name = "prefilter"

    def __init__(
        self,
        model,
        width: int = WIDTH,
        weights=None,
        labels=None,
        robot: Robot | None = None,
        fit_pairs: int = 4096,
        seed: int = 0,
        embedding=None,
    ):
        from .embedding import EmbeddingDistance

        self.network = SVDistance(model, robot)
        super().__init__(self.network.dof)
        if not (isinstance(width, (int, np.integer)) and width >= 1):
            raise MetricError(f"width must be a positive integer, got {width!r}")
        self.width = int(width)
        if embedding is not None:
            first = (
                embedding
                if isinstance(embedding, EmbeddingDistance)
                else EmbeddingDistance(embedding, robot)
            )
            first.check_dof(self.dof, "the network")
            if first.model.robot_name != model.robot_name:
                raise MetricError(
                    f"the embedding is for {first.model.robot_name!r}, the network for "
                    f"{model.robot_name!r}"
                )
            self.prefilter = first
            self.name = "prefilter-embedding"
            return
        if weights is None:
            if labels is None:
                rng = np.random.default_rng(seed)
                q1, q2 = sample_pairs(model.lower, model.upper, int(fit_pairs), rng)
                labels = (q1, q2, model.predict(q1, q2))
            weights, _ = fit_weights(*labels)
        self.prefilter = EuclideanDistance(self.dof, weights)

    def __repr__(self) -> str:
        first = ""
        if not isinstance(self.prefilter, EuclideanDistance):
            first = f", embedding={self.prefilter.model!r}"
        return f"PrefilterDistance({self.network.model!r}, width={self.width}{first})"

    def node_distances(self, q, nodes, index=None) -> np.ndarray:
        """Distances to a planner's nodes; an embedding first stage caches φ per node."""
        if isinstance(self.prefilter, EuclideanDistance):
            return super().node_distances(q, nodes, index)
        import time

        a = self._config(q, "q")
        states = nodes.states if index is None else nodes.states[index]
        if len(states) == 0:
            return np.empty(0)
        start = time.perf_counter()
        if len(states) <= self.width:
            out = self.network._distances(a, states)
        else:
            d = self.prefilter.node_distances(a, nodes, index)
            keep = np.argpartition(d, self.width - 1)[: self.width]
            out = np.full(len(states), np.inf)
            out[keep] = self.network._distances(a, states[keep])
        self.seconds += time.perf_counter() - start
        self.calls += 1
        return out

    def candidates(self, q, Q) -> np.ndarray:
        """Indices into ``Q`` of the ``width`` states the prefilter keeps."""
        Q = np.asarray(Q, dtype=np.float64)
        if len(Q) <= self.width:
            return np.arange(len(Q))
        d = self.prefilter._distances(np.asarray(q, dtype=np.float64), Q)
        return np.argpartition(d, self.width - 1)[: self.width]

    def _distances(self, q, Q):
        if len(Q) <= self.width:
            return self.network._distances(q, Q)
        keep = self.candidates(q, Q)
        out = np.full(len(Q), np.inf)
        out[keep] = self.network._distances(q, Q[keep])
        return out

    def _pairwise(self, A, B):
        return self.network._pairwise(A, B)


def recall(metric: PrefilterDistance, queries, candidates, k: int = 10) -> float:
    """Share of the network's own ``k`` nearest that the prefiltered ranking also returns.

    Args:
        metric: the prefiltered metric.
        queries: (m, dof) query configurations.
        candidates: (n, dof) states searched for each query.
        k: neighbours compared.
    """
    Q = np.asarray(candidates, dtype=np.float64)
    hits = 0
    for q in np.atleast_2d(queries):
        full = np.argsort(metric.network._distances(q, Q))[:k]
        pre = np.argsort(metric._distances(q, Q))[:k]
        hits += len(np.intersect1d(full, pre))
    return hits / (k * len(np.atleast_2d(queries)))
