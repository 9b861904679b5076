"""The distance-metric interface that the planners use, and its two basic implementations.

A planner asks one question of a metric: how far is ``q`` from each of these ``n`` states?
:meth:`Metric.distances` answers it with one call (for :class:`SVDistance`, one forward pass
of the network over ``n`` pairs), which is what keeps a Python planner fast: a torch or numpy
pass over a thousand pairs costs about as much as a few single ones.

SV′ is not a metric in the mathematical sense: ``SV′(q, q)`` is the robot's own volume, not
zero, and the triangle inequality need not hold. The planners only rank candidates by it and
add it up along paths, which is all the paper asks of it.
"""

from __future__ import annotations

import abc
import time

import numpy as np
from ompl import base as ob

from ..errors import MetricError
from ..robots import Robot

_FLOAT64 = np.dtype(np.float64)


class Metric(abc.ABC):
    """A distance between configurations, batched one-against-many.

    Subclasses implement :meth:`_distances`; the public methods validate shapes, accept OMPL
    states, and count calls and time (``calls``, ``seconds``) for the planners' reports.

    Attributes:
        dof: the dimension of the configurations.
        name: a short name for reports.
        calls: number of batched evaluations so far.
        seconds: time spent in them.
    """

    name = "metric"

    def __init__(self, dof: int):
        if not (isinstance(dof, (int, np.integer)) and dof >= 1):
            raise MetricError(f"dof must be a positive integer, got {dof!r}")
        self.dof = int(dof)
        self.calls = 0
        self.seconds = 0.0

    def __repr__(self) -> str:
        return f"{type(self).__name__}(dof={self.dof})"

    @abc.abstractmethod
    def _distances(self, q: np.ndarray, Q: np.ndarray) -> np.ndarray:
        """Distances from ``q`` (dof,) to each row of ``Q`` (n, dof), as float64 (n,)."""

    def _pairwise(self, A: np.ndarray, B: np.ndarray) -> np.ndarray:
        """Row-wise distances between ``A`` and ``B`` (n, dof); default: one query per row."""
        return np.array([self._distances(a, b[None])[0] for a, b in zip(A, B)])

    def distances(self, q, Q) -> np.ndarray:
        """Distances from one configuration ``q`` (dof,) to many ``Q`` (n, dof), shape (n,)."""
        a = self._config(q, "q")
        B = self._batch(Q, "Q")
        if len(B) == 0:
            return np.empty(0)
        start = time.perf_counter()
        out = self._distances(a, B)
        self.seconds += time.perf_counter() - start
        self.calls += 1
        return out

    def node_distances(self, q, nodes, index=None) -> np.ndarray:
        """Distances from ``q`` to the nodes a planner stores in a :class:`NodeArray`.

        What the planners call for their nearest-neighbour queries. The default is
        ``distances(q, nodes.states[index])``; a metric with a per-state part
        (:class:`~sv_planning.planning.EmbeddingDistance`) overrides it to keep that part
        for every node, computed once, in a cache keyed by ``nodes``.

        Args:
            q: the query configuration (dof,).
            nodes: the planner's :class:`~sv_planning.planning.graph.NodeArray` (a tree or
                roadmap); only appended to between calls, or cleared.
            index: indices of the nodes to measure (all when None).
        """
        states = nodes.states if index is None else nodes.states[index]
        return self.distances(q, states)

    def nearest_node(self, q, nodes) -> int:
        """The index of the node nearest to ``q``: a tree planner's query, its ``argmin``.

        ``int(np.argmin(node_distances(q, nodes)))`` (the first of equal distances); a
        metric that can answer without the array of every distance overrides it
        (:class:`~sv_planning.planning.EmbeddingDistance`: one C call).

        Raises:
            MetricError: ``nodes`` is empty, or as :meth:`node_distances`.
        """
        d = self.node_distances(q, nodes)
        if len(d) == 0:
            raise MetricError("nearest_node needs at least one node")
        return int(np.argmin(d))

    def pairwise(self, A, B) -> np.ndarray:
        """Distances between matching rows of ``A`` and ``B`` (n, dof), shape (n,)."""
        a, b = self._batch(A, "A"), self._batch(B, "B")
        if a.shape != b.shape:
            raise MetricError(f"A and B must have the same shape, got {a.shape} and {b.shape}")
        if len(a) == 0:
            return np.empty(0)
        start = time.perf_counter()
        out = self._pairwise(a, b)
        self.seconds += time.perf_counter() - start
        self.calls += 1
        return out

    def distance(self, a, b) -> float:
        """The distance between two configurations, given as arrays or OMPL states."""
        return float(self.distances(self._config(a, "a"), self._config(b, "b")[None])[0])

    def path_length(self, waypoints) -> float:
        """The sum of the distances between consecutive waypoints (n, dof)."""
        W = self._batch(waypoints, "waypoints")
        if len(W) < 2:
            return 0.0
        return float(self.pairwise(W[:-1], W[1:]).sum())

    def reset_counters(self) -> None:
        """Zero ``calls`` and ``seconds``."""
        self.calls = 0
        self.seconds = 0.0

    def check_dof(self, dof: int, what: str = "the state space") -> None:
        """Raise :class:`MetricError` unless this metric is for ``dof``-dimensional states."""
        if int(dof) != self.dof:
            raise MetricError(
                f"{type(self).__name__} is for {self.dof}-dimensional configurations, "
                f"{what} has {dof}"
            )

    def _config(self, q, what: str) -> np.ndarray:
        if type(q) is np.ndarray and q.dtype is _FLOAT64 and q.shape == (self.dof,):
            return q  # what a planner hands over: checked in a few hundred nanoseconds
        if isinstance(q, ob.State):
            if not isinstance(q, ob.RealVectorStateType):
                raise MetricError(
                    f"{what}: cannot read a plain ob.State; pass a numpy array "
                    "(see StateConverter.to_array)"
                )
            return np.array([q[i] for i in range(self.dof)])
        arr = np.asarray(q, dtype=np.float64)
        if arr.shape != (self.dof,):
            raise MetricError(f"{what} must have shape ({self.dof},), got {arr.shape}")
        return arr

    def _batch(self, Q, what: str) -> np.ndarray:
        arr = np.asarray(Q, dtype=np.float64)
        if arr.ndim != 2 or arr.shape[1] != self.dof:
            raise MetricError(f"{what} must have shape (n, {self.dof}), got {arr.shape}")
        return arr


class EuclideanDistance(Metric):
    """``d(a, b) = sqrt(sum_i w_i (a_i - b_i)^2)``, with unit weights unless given.

    Args:
        dof: the dimension (or a :class:`Robot`, whose dof is used).
        weights: non-negative weights (dof,), not all zero.
    """

    name = "euclidean"

    def __init__(self, dof: int | Robot, weights=None):
        super().__init__(dof.dof if isinstance(dof, Robot) else dof)
        if weights is None:
            w = np.ones(self.dof)
        else:
            w = np.asarray(weights, dtype=np.float64)
            if w.shape != (self.dof,) or not np.isfinite(w).all() or (w < 0).any() or w.sum() == 0:
                raise MetricError(
                    f"weights must be {self.dof} finite non-negative numbers, not all zero; "
                    f"got {weights!r}"
                )
        self.weights = w
        self._unit = bool(np.all(w == 1.0))

    def __repr__(self) -> str:
        if self._unit:
            return f"EuclideanDistance(dof={self.dof})"
        return f"EuclideanDistance(dof={self.dof}, weights={np.round(self.weights, 4).tolist()})"

    def _distances(self, q, Q):
        d = Q - q
        if self._unit:
            return np.sqrt(np.einsum("ij,ij->i", d, d))
        return np.sqrt(np.einsum("ij,ij,j->i", d, d, self.weights))

    def _pairwise(self, A, B):
        return self._distances(np.zeros(self.dof), B - A)


class SVDistance(Metric):
    """SV′(a, b): the swept volume (m³) of the straight motion, as a trained network predicts.

    Args:
        model: an :class:`~sv_planning.learn.SVModel` (``load_pretrained`` or ``SVModel.load``).
        robot: if given, the model must have been trained for this robot (name, dof, bounds).

    Raises:
        MetricError: ``model`` is not an SVModel.
        CheckpointError: the model was made for another robot.
    """

    name = "sv"

    def __init__(self, model, robot: Robot | None = None):
        from ..learn.checkpoint import SVModel

        if not isinstance(model, SVModel):
            raise MetricError(f"SVDistance needs an SVModel, got {type(model).__name__}")
        super().__init__(model.dof)
        if robot is not None:
            model.check_robot(robot)
        self.model = model

    def __repr__(self) -> str:
        return f"SVDistance({self.model!r})"

    def _distances(self, q, Q):
        return self.model.predict(q, Q)

    def _pairwise(self, A, B):
        return self.model.predict(A, B)


def path_sv(model, waypoints) -> float:
    """The model's swept-volume estimate of a path: the sum of SV′ over its segments (m³)."""
    W = np.atleast_2d(np.asarray(waypoints, dtype=np.float64))
    if len(W) < 2:
        return 0.0
    return float(model.predict(W[:-1], W[1:]).sum())
