"""RRT-Connect with any metric: two trees, grown towards samples and towards each other.

Each iteration samples a configuration, extends one tree one step towards it (the nearest
node under the metric, one batched call), and then connects the other tree towards the new
node: the other tree's nearest node (one more call) is extended step after step along the
straight line until it reaches the node or is blocked. The connect phase keeps extending
from the node it just added instead of searching again (Kuffner and LaValle's CONNECT), which
saves metric calls: on a straight line the last node added is the natural one to go on from.

A step is a whole ``range`` unless its target is nearer, and OMPL's RRT-Connect adds nothing
when that step collides. A tree whose root sits in a pocket (an arm reaching into a shelf)
can then stay at one node for thousands of iterations, every full step from it colliding,
until the other tree happens to reach it. ``RRTConnectOptions(backoff=f)`` tries one more,
shorter step from the same node when a step collides, ``f × range`` long, so such a tree
creeps out of its pocket and a connect creeps closer to its target.
"""

from __future__ import annotations

from dataclasses import dataclass
from numbers import Real

import numpy as np
from ompl import base as ob

from ..errors import PlanningError
from .graph import Tree
from .metric import Metric
from .planner import MetricPlanner, Status, resolve_options, status

#: the ``backoff`` of ``make_planner("rrtconnectbackoff")``
BACKOFF = 0.25


@dataclass(frozen=True)
class RRTConnectOptions:
    """Options of :class:`RRTConnect`.

    Attributes:
        range: longest step (C-space, Euclidean); None: 0.2 × the space's maximum extent.
        seed: the sampler's seed; None draws one from OMPL's RNG.
        capacity: nodes preallocated per tree (the arrays double when full).
        backoff: when a step collides, one more step from the same node towards the same
            target, ``backoff × range`` long (0 < backoff < 1), unless the failed step was
            no longer; None: no second step, as OMPL's RRT-Connect.
    """

    range: float | None = None
    seed: int | None = None
    capacity: int = 1024
    backoff: float | None = None

    def __post_init__(self) -> None:
        if self.range is not None and not self.range > 0:
            raise PlanningError(f"range must be positive, got {self.range!r}")
        number = isinstance(self.backoff, Real) and not isinstance(self.backoff, bool)
        if self.backoff is not None and not (number and 0.0 < self.backoff < 1.0):
            raise PlanningError(f"backoff must be in (0, 1) or None, got {self.backoff!r}")


class RRTConnect(MetricPlanner):
    """Bidirectional RRT whose nearest-neighbour queries use ``metric``.

    Args:
        si: the SpaceInformation.
        metric: any :class:`Metric` (default: Euclidean).
        options: an :class:`RRTConnectOptions`; keyword arguments override its fields.
    """

    def __init__(
        self,
        si: ob.SpaceInformation,
        metric: Metric | None = None,
        options: RRTConnectOptions | None = None,
        **overrides,
    ):
        options = resolve_options(RRTConnectOptions, options, overrides, "RRTConnect")
        name = "RRTConnectBackoff" if options.backoff else "RRTConnect"
        super().__init__(si, metric, options, f"{name}[{(metric and metric.name) or 'euclidean'}]")
        self.start_tree = Tree(self.dof, options.capacity)
        self.goal_tree = Tree(self.dof, options.capacity)

    def _clear(self) -> None:
        super()._clear()
        self.start_tree.clear()
        self.goal_tree.clear()

    def _graph(self):
        a, b = self.start_tree, self.goal_tree
        nodes = np.concatenate([a.states, b.states])
        parents = np.concatenate([a.parents, np.where(b.parents >= 0, b.parents + a.n, -1)])
        child = np.flatnonzero(parents >= 0)
        edges = np.stack([parents[child], child], axis=1) if len(child) else np.empty((0, 2), int)
        starts = np.flatnonzero(a.parents < 0).tolist()
        goals = (np.flatnonzero(b.parents < 0) + a.n).tolist()
        return nodes, edges, starts, goals

    def _extend(self, tree: Tree, near: int, target: np.ndarray, step: float):
        """One step from node ``near`` towards ``target``: (new index or None, reached).

        With ``backoff``, a colliding step is followed by one ``backoff × step`` long.
        """
        q_near = tree[near]
        q_new, reached = self.steer(q_near, target, step)
        if self.check_motion(q_near, q_new):
            return tree.add(q_new, near), reached
        if not self.options.backoff:
            return None, False
        short = self.options.backoff * step
        d = q_new - q_near
        if float(np.sqrt(d @ d)) <= short:  # the failed step was no longer than a short one
            return None, False
        q_new, reached = self.steer(q_near, target, short)
        if not self.check_motion(q_near, q_new):
            return None, False
        return tree.add(q_new, near), reached

    def _solve(self, ptc):
        if not self.goal_is_sampleable():
            return status(Status.UNRECOGNIZED_GOAL_TYPE)
        a, b = self.start_tree, self.goal_tree
        new_starts = self.starts()
        if new_starts and a.n:  # a new query
            self._clear()
        for q in new_starts:
            a.add(q)
        for q in self.goals(ptc):
            b.add(q)
        invalid = self.input_status(list(range(a.n)), list(range(b.n)))
        if invalid is not None:
            return invalid
        step = self.range()
        grow, other = a, b
        while not ptc():
            self._counters["iterations"] += 1
            target = self.sample()
            near = self.metric.nearest_node(target, grow)
            i, _ = self._extend(grow, near, target, step)
            if i is not None:
                q_new = grow[i]
                j = self.metric.nearest_node(q_new, other)
                reached = False
                while j is not None and not reached:
                    j, reached = self._extend(other, j, q_new, step)
                if reached:
                    half_a, half_b = grow.branch(i), other.branch(j)
                    if grow is b:
                        half_a, half_b = half_b, half_a
                    # both halves end at the same configuration: keep it once
                    return self.add_solution(np.concatenate([half_a, half_b[::-1][1:]]))
            grow, other = other, grow
        return status(Status.TIMEOUT)
