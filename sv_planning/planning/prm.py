"""PRM with any metric: k-nearest or radius connections, SV-weighted shortest paths.

Each iteration samples a valid configuration, asks the metric for its distance to every
roadmap node in one call, and tries straight-line connections to the ``k`` nearest (or to
those within ``radius``, nearest first, at most ``max_neighbors``; or, with
``connection="components"``, to the nearest of the ``candidates`` nearest that are not
yet in the new node's component, at most ``k`` of them). Edges are weighted by
the metric, so with :class:`SVDistance` the returned path is the roadmap path of least total
SV′. The roadmap is kept across ``solve`` calls (multi-query) until ``clear()``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from ompl import base as ob

from ..errors import PlanningError
from .graph import Roadmap
from .metric import Metric
from .planner import MetricPlanner, Status, resolve_options, status


@dataclass(frozen=True)
class PRMOptions:
    """Options of :class:`PRM`.

    Attributes:
        connection: ``"k"`` (k-nearest), ``"radius"``, or ``"components"``: the new node
            looks at its ``candidates`` nearest nodes and tries them nearest first,
            skipping every node already in its own component, until it has tried ``k``
            motions. Each motion tried can join a component the node is not yet in, and
            nodes of a component it already joined cost nothing, so it spends its ``k``
            attempts on connectivity (with SV′, the nearest by SV′ are often the same
            place at other orientations, one component).
        k: neighbours tried per new node with ``"k"`` (OMPL's PRM default: 10), and the
            most motions tried per new node with ``"components"``.
        radius: with ``"radius"``, connect to nodes whose metric distance is at most this
            (in the metric's unit: m³ for SV′).
        max_neighbors: with ``"radius"``, at most this many, nearest first.
        candidates: with ``"components"``, how many of the nearest nodes are looked at
            (``python -m benchmarks.research.prm_neighbours --candidates`` measures 15 to 100).
        skip_same_component: try no edge to a node already in the new node's component
            (a sparser roadmap, fewer motion checks, paths less short).
        seed: the sampler's seed; None draws one from OMPL's RNG.
        capacity: nodes preallocated (the arrays double when full).
    """

    connection: str = "k"
    k: int = 10
    radius: float | None = None
    max_neighbors: int = 30
    candidates: int = 60
    skip_same_component: bool = False
    seed: int | None = None
    capacity: int = 1024

    def __post_init__(self) -> None:
        if self.connection not in ("k", "radius", "components"):
            raise PlanningError(
                f"connection must be 'k', 'radius' or 'components', got {self.connection!r}"
            )
        if self.connection == "radius" and not (self.radius and self.radius > 0):
            raise PlanningError(f"the radius variant needs a positive radius, got {self.radius!r}")
        if self.k < 1 or self.max_neighbors < 1 or self.candidates < 1:
            raise PlanningError(
                f"k, max_neighbors and candidates must be >= 1, got {self.k}, "
                f"{self.max_neighbors}, {self.candidates}"
            )


class RoadmapPlanner(MetricPlanner):
    """What PRM and Lazy PRM share: a multi-query roadmap, its start and goal nodes.

    Subclasses implement :meth:`add_milestone` and :meth:`_solve`; :meth:`_begin_query`
    adds the query's new starts and goals to the roadmap (they replace the old ones).
    """

    def __init__(self, si: ob.SpaceInformation, metric: Metric | None, options, name: str):
        super().__init__(si, metric, options, f"{name}[{(metric and metric.name) or 'euclidean'}]")
        self.roadmap = Roadmap(self.dof, options.capacity)
        self._start_ids: list[int] = []
        self._goal_ids: list[int] = []

    def _clear(self) -> None:
        super()._clear()
        self.roadmap.clear()
        self._start_ids, self._goal_ids = [], []

    def _graph(self):
        e = self.roadmap.edges
        both = np.concatenate([e, e[:, ::-1]]) if len(e) else e
        return self.roadmap.states, both, self._start_ids, self._goal_ids

    def add_milestone(self, q: np.ndarray) -> int:
        """Add a valid configuration to the roadmap and connect it; returns its index."""
        raise NotImplementedError

    def _begin_query(self) -> ob.PlannerStatus | None:
        """Add the new starts and goals; a status to return at once, or None to plan."""
        if not self.goal_is_sampleable():
            return status(Status.UNRECOGNIZED_GOAL_TYPE)
        # the roadmap is kept across queries; new starts or goals replace the old ones
        new_starts = [self.add_milestone(q) for q in self.starts()]
        self._start_ids = new_starts or self._start_ids
        new_goals = [self.add_milestone(q) for q in self.goals()]
        self._goal_ids = new_goals or self._goal_ids
        return self.input_status(self._start_ids, self._goal_ids)

    def _connected(self) -> bool:
        rm = self.roadmap
        starts = {rm.component(s) for s in self._start_ids}
        return any(rm.component(g) in starts for g in self._goal_ids)

    @staticmethod
    def _k_nearest(d: np.ndarray, k: int) -> np.ndarray:
        """Indices of the ``k`` smallest finite distances in ``d``, in no order."""
        k = min(k, len(d))
        idx = np.argpartition(d, k - 1)[:k] if k < len(d) else np.arange(len(d))
        return idx[np.isfinite(d[idx])]


class PRM(RoadmapPlanner):
    """Probabilistic roadmap whose neighbours and edge weights come from ``metric``.

    Args:
        si: the SpaceInformation (e.g. ``ss.getSpaceInformation()``).
        metric: any :class:`Metric` (default: Euclidean).
        options: a :class:`PRMOptions`; keyword arguments override its fields.
    """

    def __init__(
        self,
        si: ob.SpaceInformation,
        metric: Metric | None = None,
        options: PRMOptions | None = None,
        **overrides,
    ):
        options = resolve_options(PRMOptions, options, overrides, "PRM")
        names = {"k": "PRM", "radius": "PRMradius", "components": "PRMcomponents"}
        super().__init__(si, metric, options, names[options.connection])

    def _neighbours(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Indices and distances of the nodes to try, nearest first."""
        rm = self.roadmap
        if rm.n == 0:
            return np.empty(0, dtype=np.int64), np.empty(0)
        d = self.metric.node_distances(q, rm)
        opts = self.options
        if opts.connection == "k":
            idx = self._k_nearest(d, opts.k)
        elif opts.connection == "components":
            idx = self._k_nearest(d, opts.candidates)
        else:
            idx = np.flatnonzero(d <= opts.radius)
            idx = idx[np.isfinite(d[idx])]
        idx = idx[np.argsort(d[idx], kind="stable")]
        if opts.connection == "radius":
            idx = idx[: opts.max_neighbors]
        return idx, d[idx]

    def add_milestone(self, q: np.ndarray) -> int:
        """Add a valid configuration to the roadmap and connect it; returns its index."""
        idx, dist = self._neighbours(q)
        rm = self.roadmap
        i = rm.add(q)
        opts = self.options
        skip = opts.skip_same_component or opts.connection == "components"
        budget = opts.k if opts.connection == "components" else len(idx)
        for j, w in zip(idx, dist):
            if budget == 0:
                break
            if skip and rm.component(int(j)) == rm.component(i):
                continue
            budget -= 1
            if self.check_motion(rm[int(j)], q):
                rm.connect(int(j), i, float(w))
        return i

    def _solve(self, ptc):
        stop = self._begin_query()
        if stop is not None:
            return stop
        while not self._connected():
            if ptc():
                return status(Status.TIMEOUT)
            self._counters["iterations"] += 1
            q = self.sample()
            if self.is_valid(q):
                self.add_milestone(q)
        path = self.roadmap.shortest_path(self._start_ids, self._goal_ids)
        if path is None:  # pragma: no cover - connected components always have a path
            return status(Status.TIMEOUT)
        return self.add_solution(self.roadmap.states[path])
