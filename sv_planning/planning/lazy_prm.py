"""Lazy PRM with any metric: edges are checked only when a shortest path needs them.

Bohlin and Kavraki's Lazy PRM (ICRA 2000), as OMPL's ``og.LazyPRM`` does it: each
iteration samples a valid configuration and joins it to its ``k`` nearest roadmap nodes
under the metric *without* checking the motions. Once start and goal share a component,
the lightest roadmap path (edges weighted by the metric) is checked edge by edge, from
the start (or heaviest edge first, ``check_order="heaviest"``); an edge that fails is
removed and the next lightest path is tried, until a path is valid or start and goal fall
apart again. An edge is checked at most once.

With :class:`SVDistance` the candidate path is the one of least total SV′, the one least
likely to hit anything, so few edges are checked in vain; with Euclidean distance it is
the shortest in C-space. Nodes are checked when sampled (one state check each), edges
lazily.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from ompl import base as ob

from ..errors import PlanningError
from .metric import Metric
from .planner import Status, resolve_options, status
from .prm import RoadmapPlanner

UNKNOWN, VALID, INVALID = 0, 1, -1
CHECK_ORDERS = ("path", "heaviest")


@dataclass(frozen=True)
class LazyPRMOptions:
    """Options of :class:`LazyPRM`.

    Attributes:
        k: neighbours joined per new node (10, as for our PRM).
        check_order: the order in which a candidate path's unchecked edges are checked:
            ``"path"`` from start to goal (as OMPL's LazyPRM), or ``"heaviest"`` first, the
            edge of largest metric weight (with SV′, the one that sweeps most and is most
            likely to collide, so that an invalid path is found invalid sooner).
        seed: the sampler's seed; None draws one from OMPL's RNG.
        capacity: nodes preallocated (the arrays double when full).
    """

    k: int = 10
    check_order: str = "path"
    seed: int | None = None
    capacity: int = 1024

    def __post_init__(self) -> None:
        if self.k < 1:
            raise PlanningError(f"k must be >= 1, got {self.k}")
        if self.check_order not in CHECK_ORDERS:
            raise PlanningError(
                f"check_order must be one of {', '.join(CHECK_ORDERS)}, got {self.check_order!r}"
            )


class LazyPRM(RoadmapPlanner):
    """Lazy probabilistic roadmap whose neighbours and edge weights come from ``metric``.

    Args:
        si: the SpaceInformation.
        metric: any :class:`Metric` (default: Euclidean).
        options: a :class:`LazyPRMOptions`; keyword arguments override its fields.

    Attributes:
        roadmap: nodes and every edge made (checked or not); ``edge_state`` says which
            are valid (1), invalid (-1) or not yet checked (0).
    """

    def __init__(
        self,
        si: ob.SpaceInformation,
        metric: Metric | None = None,
        options: LazyPRMOptions | None = None,
        **overrides,
    ):
        options = resolve_options(LazyPRMOptions, options, overrides, "LazyPRM")
        self._state: list[int] = []  # per edge: UNKNOWN, VALID or INVALID
        self._edge: dict[tuple[int, int], int] = {}  # (i, j), i < j -> edge index
        name = "LazyPRM" if options.check_order == "path" else "LazyPRMheaviest"
        super().__init__(si, metric, options, name)

    def _clear(self) -> None:
        super()._clear()
        self._state = []
        self._edge = {}

    @property
    def edge_state(self) -> np.ndarray:
        """Per edge of ``roadmap.edges``: 1 valid, -1 invalid, 0 not checked, (m,)."""
        return np.array(self._state, dtype=np.int64)

    def _graph(self):
        nodes, both, starts, goals = super()._graph()
        keep = np.tile(self.edge_state != INVALID, 2)
        return nodes, both[keep], starts, goals

    def add_milestone(self, q: np.ndarray) -> int:
        """Add a valid configuration and join it, unchecked, to its k nearest nodes."""
        rm = self.roadmap
        if rm.n:
            d = self.metric.node_distances(q, rm)
            idx = self._k_nearest(d, self.options.k)
        else:
            idx, d = np.empty(0, dtype=np.int64), np.empty(0)
        i = rm.add(q)
        for j in idx:
            self._edge[(int(j), i)] = len(self._state)
            rm.connect(int(j), i, float(d[j]))
            self._state.append(UNKNOWN)
        return i

    def _checked_path(self, ptc) -> list[int] | None:
        """A lightest start-goal path whose edges all check valid; None if none is left."""
        rm = self.roadmap
        while not ptc():
            usable = self.edge_state != INVALID
            path = rm.shortest_path(self._start_ids, self._goal_ids, usable=usable)
            if path is None:
                return None
            edges = [(self._edge[(min(a, b), max(a, b))], a, b) for a, b in zip(path, path[1:])]
            if self.options.check_order == "heaviest":
                edges.sort(key=lambda e: -rm.weights[e[0]])
            for k, a, b in edges:  # each motion in the direction the path takes it
                if self._state[k] == VALID:
                    continue
                if self.check_motion(rm[a], rm[b]):
                    self._state[k] = VALID
                    continue
                self._state[k] = INVALID
                rm.recompute_components(self.edge_state != INVALID)
                if not self._connected():
                    return None
                break
            else:
                return path
        return None

    def _solve(self, ptc):
        stop = self._begin_query()
        if stop is not None:
            return stop
        while not ptc():
            if self._connected():
                path = self._checked_path(ptc)
                if path is not None:
                    return self.add_solution(self.roadmap.states[path])
                continue
            self._counters["iterations"] += 1
            q = self.sample()
            if self.is_valid(q):
                self.add_milestone(q)
        return status(Status.TIMEOUT)
