"""RRT with any metric: the nearest node is the metric's nearest, the step a straight line.

Each iteration samples a configuration (the goal with probability ``goal_bias``), finds the
tree node nearest to it under the metric (one batched call over the whole tree), steps at
most ``range`` (Euclidean, in C-space) along the straight line towards it, and adds the new
node if the motion validator accepts the step. Without an exact solution when time runs
out, the branch ending nearest (Euclidean) to a goal state is returned as approximate.

A goal sample goes to the nearest node that has not yet stepped towards that goal. The step
from a node towards a fixed goal is always the same motion, so OMPL's RRT, which always
takes the nearest node, tests a motion that failed once again at every later goal sample
until a nearer node appears; near a goal behind an obstacle that can be most of the goal
bias. ``RRTOptions(retry_goal=True)`` restores that behaviour.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from ompl import base as ob

from ..errors import PlanningError
from .graph import Tree
from .metric import Metric
from .planner import MetricPlanner, Status, resolve_options, status


@dataclass(frozen=True)
class RRTOptions:
    """Options of :class:`RRT`.

    Attributes:
        range: longest step (C-space, Euclidean); None: 0.2 × the space's maximum extent.
        goal_bias: probability of steering towards a goal state (OMPL's default 0.05).
        seed: the sampler's seed; None draws one from OMPL's RNG.
        capacity: nodes preallocated (the arrays double when full).
        retry_goal: True: a goal sample always steers from the nearest node, as OMPL's RRT
            does, even when that node's step towards the goal was already tested. False: each
            node steps towards each goal at most once, a goal sample going to the nearest
            node not yet tried (a uniform sample once every node has been).
    """

    range: float | None = None
    goal_bias: float = 0.05
    seed: int | None = None
    capacity: int = 1024
    retry_goal: bool = False

    def __post_init__(self) -> None:
        if self.range is not None and not self.range > 0:
            raise PlanningError(f"range must be positive, got {self.range!r}")
        if not 0.0 <= self.goal_bias <= 1.0:
            raise PlanningError(f"goal_bias must be in [0, 1], got {self.goal_bias!r}")


class RRT(MetricPlanner):
    """Rapidly-exploring random tree whose nearest-neighbour queries use ``metric``.

    Args:
        si: the SpaceInformation.
        metric: any :class:`Metric` (default: Euclidean).
        options: an :class:`RRTOptions`; keyword arguments override its fields.
    """

    def __init__(
        self,
        si: ob.SpaceInformation,
        metric: Metric | None = None,
        options: RRTOptions | None = None,
        **overrides,
    ):
        options = resolve_options(RRTOptions, options, overrides, "RRT")
        name = "RRTretry" if options.retry_goal else "RRT"
        super().__init__(si, metric, options, f"{name}[{(metric and metric.name) or 'euclidean'}]")
        self.tree = Tree(self.dof, options.capacity)
        self._goal_qs: list[np.ndarray] = []
        self._tried: dict[int, list[int]] = {}  # goal index -> nodes that stepped towards it

    def _clear(self) -> None:
        super()._clear()
        self.tree.clear()
        self._goal_qs = []
        self._tried = {}

    def _nearest_to_goal(self, goal: int) -> int | None:
        """The nearest node to goal ``goal`` not yet tried towards it (None: every node was).

        The metric ranks only the untried nodes, so a prefiltered metric picks its
        candidates among them.
        """
        states, target = self.tree.states, self._goal_qs[goal]
        if self.options.retry_goal:
            return self.metric.nearest_node(target, self.tree)
        tried = self._tried.setdefault(goal, [])
        untried = np.ones(len(states), bool)
        untried[tried] = False
        index = np.flatnonzero(untried)
        if not len(index):
            return None
        near = int(index[np.argmin(self.metric.node_distances(target, self.tree, index))])
        tried.append(near)
        return near

    def _graph(self):
        parents = self.tree.parents
        child = np.flatnonzero(parents >= 0)
        edges = np.stack([parents[child], child], axis=1) if len(child) else np.empty((0, 2), int)
        roots = np.flatnonzero(parents < 0).tolist()
        return self.tree.states, edges, roots, []

    def _solve(self, ptc):
        tree = self.tree
        new_starts = self.starts()
        if new_starts and tree.n:  # a new query: the old tree grew from another start
            self._clear()
        for q in new_starts:
            tree.add(q)
        sampleable = self.goal_is_sampleable()
        if sampleable:
            self._goal_qs += list(self.goals())
        # a goal that cannot be sampled is only tested, so it cannot be invalid here
        invalid = self.input_status(list(range(tree.n)), self._goal_qs if sampleable else [0])
        if invalid is not None:
            return invalid
        for i in range(tree.n):
            if self.goal_satisfied(tree[i]):
                return self.add_solution(tree.branch(i))
        step, bias, rng = self.range(), self.options.goal_bias, self.rng()
        while not ptc():
            self._counters["iterations"] += 1
            near = None
            if self._goal_qs and rng.random() < bias:
                goal = int(rng.integers(len(self._goal_qs)))
                near = self._nearest_to_goal(goal)
                target = self._goal_qs[goal]
            if near is None:
                target = self.sample()
                near = self.metric.nearest_node(target, tree)
            q_new, _ = self.steer(tree[near], target, step)
            if not self.check_motion(tree[near], q_new):
                continue
            i = tree.add(q_new, near)
            if self.goal_satisfied(q_new):
                return self.add_solution(tree.branch(i))
        if not self._goal_qs:
            return status(Status.TIMEOUT)
        goals = np.asarray(self._goal_qs)
        gap = np.min(np.linalg.norm(tree.states[:, None, :] - goals[None], axis=2), axis=1)
        best = int(np.argmin(gap))
        return self.add_solution(tree.branch(best), approximate=True, difference=float(gap[best]))
