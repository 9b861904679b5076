"""`MetricPlanner`: the ``ob.Planner`` base of our metric-pluggable PRM, RRT and RRT-Connect.

How ``ob.Planner`` subclassing works in OMPL 2.0.1's nanobind bindings (found by experiment):

- The trampoline forwards ``solve(ptc)``, ``setup()``, ``clear()``, ``clearQuery()``,
  ``checkValidity()``, ``getPlannerData(data)``, ``printProperties`` and ``printSettings``
  from C++ to Python. ``super().__init__(si, name)`` is required; a Python ``solve`` gets an
  ``ob.PlannerTerminationCondition`` that is called (``ptc()``) to ask whether to stop.
  ``og.SimpleSetup.solve(t)`` calls ``setup()`` once and then ``solve(ptc)``;
  ``ompl.tools.Benchmark`` calls ``clear()`` before every run and then ``solve(ptc)``.
- ``getProblemDefinition()``, ``getSpaceInformation()`` and ``getPlannerInputStates()`` work.
  ``ProblemDefinition.getStartState(i)`` gives Python a state it later frees twice (a crash at
  interpreter exit), so starts and goals are read with ``getPlannerInputStates().nextStart()``
  and ``nextGoal(ptc)``, which return None for invalid or out-of-bounds states, exactly as
  OMPL's own planners see them; that is how INVALID_START and INVALID_GOAL are detected.
- A Python ``getPlannerData`` override works when Python calls it, but when C++ calls it
  (``SimpleSetup.getPlannerData``, ``ompl.tools.Benchmark`` after every run) nanobind cannot
  pass the ``PlannerData&`` to Python and aborts the interpreter ("Critical nanobind error").
  Calling ``super().getPlannerData(data)`` from a Python override aborts too. So these
  planners do not override it: fill a ``PlannerData`` with :meth:`fillPlannerData` or
  :meth:`planner_data`. ``PlannerData.addEdge(i, j)`` works; ``addVertex`` takes a
  ``PlannerDataVertex(state)``, which keeps a pointer, so the states are copied into the
  ``PlannerData`` with ``decoupleFromPlanner()``.
- ``addPlannerProgressProperty`` is not bound, ``PlannerData.properties`` is not bound, and
  the ``RunProperties`` that a Benchmark post-run event receives are read-only: no planner
  property defined in Python reaches an OMPL benchmark log by OMPL's own means. The counters
  are in :meth:`properties` (keys in OMPL's ``"name TYPE"`` form), and
  :class:`~sv_planning.planning.PropertyRecorder` collects them from a Benchmark's
  post-run event (which does receive our Python planner object) and merges them into the log.
- An exception escaping a Python ``solve`` propagates through ``SimpleSetup.solve``, but
  inside ``ompl.tools.Benchmark`` it aborts the interpreter; ``solve`` therefore catches it,
  logs it with ``OMPL_ERROR``, keeps it in :attr:`last_error` and returns ``CRASH``.

While a planner solves, BLAS runs on :data:`BLAS_THREADS` thread (``threadpoolctl``). A
planner asks the metric one small question after another (a few hundred rows through a
128-wide network), and OpenBLAS splits such products over all cores; when another process
keeps a core busy, each product then waits for a time slice, and nearest queries that take
0.3 ms took several: on the 2-core machine of ``docs/results.md`` with one core busy, SV′
against 200 states averaged 1 018 µs (longest 12 ms) with two BLAS threads and 276 µs
(longest 0.5 ms) with one (``python -m benchmarks.system.blas_threads``). On an idle machine
one thread is as fast at 200 states and 12 % slower at 1 000.
"""

from __future__ import annotations

import contextlib
import dataclasses
import time
from collections.abc import Iterator

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou
from threadpoolctl import ThreadpoolController

from ..errors import PlanningError
from .metric import EuclideanDistance, Metric
from .states import StateConverter

Status = ob.PlannerStatus

#: OMPL's default range of tree planners: this share of the space's maximum extent.
RANGE_FRACTION = 0.2

#: BLAS threads while a planner solves (see the module docstring); None leaves BLAS alone.
BLAS_THREADS: int | None = 1

_threadpools: ThreadpoolController | None = None


def blas_threads(limit: int | None):
    """A context manager that limits BLAS to ``limit`` threads (None: no limit)."""
    global _threadpools
    if limit is None:
        return contextlib.nullcontext()
    if _threadpools is None:  # inspecting the loaded libraries costs ~0.3 ms: do it once
        _threadpools = ThreadpoolController()
    return _threadpools.limit(limits=int(limit), user_api="blas")


def resolve_options(cls, options, overrides: dict, what: str):
    """``options`` (default ``cls()``) with keyword ``overrides`` applied to its fields."""
    options = options or cls()
    if overrides:
        try:
            options = dataclasses.replace(options, **overrides)
        except TypeError as exc:
            raise PlanningError(f"unknown {what} option: {exc}") from exc
    return options


def status(kind) -> ob.PlannerStatus:
    """An ``ob.PlannerStatus`` of the given ``ob.PlannerStatus.StatusType``."""
    return ob.PlannerStatus(kind)


class MetricPlanner(ob.Planner):
    """Shared machinery: metric, sampling, motion checks, counters, solutions, PlannerData.

    Subclasses implement :meth:`_solve` and :meth:`_graph` and may extend :meth:`_clear`.

    Attributes:
        metric: the distance used for nearest neighbours and edge weights.
        options: the planner's options dataclass.
        last_error: the exception that made the last ``solve`` return ``CRASH``, if any.
    """

    def __init__(self, si: ob.SpaceInformation, metric: Metric | None, options, name: str):
        super().__init__(si, name)
        self._si = si
        space = si.getStateSpace()
        dof = int(space.getDimension())
        self.metric = metric if metric is not None else EuclideanDistance(dof)
        if not isinstance(self.metric, Metric):
            raise PlanningError(f"metric must be a Metric, got {type(self.metric).__name__}")
        self.metric.check_dof(dof)
        self.options = options
        self.dof = dof
        self._convert = StateConverter(space)
        bounds = space.getBounds()
        self._lower = np.array(bounds.low, dtype=np.float64)
        self._upper = np.array(bounds.high, dtype=np.float64)
        self._a, self._b = si.allocState(), si.allocState()
        self._rng: np.random.Generator | None = None
        self._reseed: int | None = None
        self.sampler_seed: int | None = None
        self.last_error: Exception | None = None
        self.last_solution: tuple[np.ndarray, bool] | None = None  # (waypoints, approximate)
        self._counters = self._zero_counters()

    # ------------------------------------------------------------------ OMPL's virtuals
    def solve(self, ptc: ob.PlannerTerminationCondition) -> ob.PlannerStatus:
        """Plan until a solution is found or ``ptc()`` says stop (OMPL's entry point)."""
        self.last_error = None
        checks0, calls0, secs0 = self._checks(), self.metric.calls, self.metric.seconds
        start = time.perf_counter()
        try:
            with blas_threads(BLAS_THREADS):
                return self._solve(ptc)
        except Exception as exc:  # an exception must not cross into C++ (see module doc)
            self.last_error = exc
            ou.OMPL_ERROR(f"{self.getName()}: {type(exc).__name__}: {exc}")
            return status(Status.CRASH)
        finally:
            c = self._counters
            c["collision_checks"] += self._checks() - checks0
            c["metric_calls"] += self.metric.calls - calls0
            c["metric_seconds"] += self.metric.seconds - secs0
            c["solve_seconds"] += time.perf_counter() - start

    def clear(self) -> None:
        """Forget the roadmap or trees and zero the counters."""
        super().clear()
        self._clear()

    # ------------------------------------------------------------------ for subclasses
    def _solve(self, ptc) -> ob.PlannerStatus:
        raise NotImplementedError

    def _clear(self) -> None:
        self._rng = None
        self.sampler_seed = None
        self.last_solution = None
        self._counters = self._zero_counters()

    def _graph(self) -> tuple[np.ndarray, np.ndarray, list[int], list[int]]:
        """Nodes (n, dof), directed edges (m, 2), start indices, goal indices."""
        raise NotImplementedError

    def rng(self) -> np.random.Generator:
        """The sampler's generator, made at the first draw after a clear.

        Its seed (kept in :attr:`sampler_seed`): the one given to :meth:`reseed`, else
        ``options.seed``, else one drawn from OMPL's RNG, so ``ompl.util.RNG.setSeed(s)``
        before planning makes runs repeatable.
        """
        if self._rng is None:
            seed = self._reseed if self._reseed is not None else getattr(self.options, "seed", None)
            if seed is None:
                seed = ou.RNG().uniformInt(0, 2**31 - 2)
            self.sampler_seed = int(seed)
            self._rng = np.random.default_rng(seed)
        return self._rng

    def reseed(self, seed: int | None) -> None:
        """Seed the sampler of the next solve, and of every solve after a clear, with ``seed``.

        Two planners reseeded alike draw the same samples (and goal-bias coin flips), so
        their runs differ only by what they do with them, e.g. by metric: what a benchmark
        comparing metrics wants (common random numbers). None goes back to
        ``options.seed`` or OMPL's RNG.
        """
        if seed is not None and not (isinstance(seed, (int, np.integer)) and seed >= 0):
            raise PlanningError(f"seed must be a non-negative integer or None, got {seed!r}")
        self._reseed = None if seed is None else int(seed)
        self._rng = None

    def sample(self) -> np.ndarray:
        """A configuration drawn uniformly within the bounds."""
        return self.rng().uniform(self._lower, self._upper)

    def is_valid(self, q) -> bool:
        """The SpaceInformation's validity check of one configuration."""
        return self._si.isValid(self._convert.to_state(q, self._a))

    def check_motion(self, q1, q2) -> bool:
        """The SpaceInformation's motion validator on the straight line ``q1 -> q2``."""
        self._counters["local_attempts"] += 1
        ok = self._si.checkMotion(
            self._convert.to_state(q1, self._a), self._convert.to_state(q2, self._b)
        )
        if not ok:
            self._counters["local_failures"] += 1
        return ok

    def range(self) -> float:
        """The steering step: ``options.range``, else 0.2 × the space's maximum extent."""
        value = getattr(self.options, "range", None)
        return float(value) if value else RANGE_FRACTION * self._si.getMaximumExtent()

    def steer(self, q_from: np.ndarray, q_to: np.ndarray, step: float) -> tuple[np.ndarray, bool]:
        """At most ``step`` (Euclidean) from ``q_from`` along the line to ``q_to``.

        Returns:
            ``(q, reached)``: the new configuration and whether it is ``q_to`` itself.
        """
        d = q_to - q_from
        length = float(np.sqrt(d @ d))
        if length <= step:
            return q_to.copy(), True
        return q_from + d * (step / length), False

    def starts(self) -> list[np.ndarray]:
        """Valid start configurations not yet seen (via PlannerInputStates)."""
        pis = self.getPlannerInputStates()
        out = []
        while True:
            s = pis.nextStart()
            if s is None:
                break
            out.append(self._convert.to_array(s))
        return out

    def goals(self, ptc=None) -> Iterator[np.ndarray]:
        """Valid goal configurations not yet seen; ``ptc`` lets a goal sampler wait."""
        pis = self.getPlannerInputStates()
        while pis.haveMoreGoalStates():
            g = pis.nextGoal(ptc) if ptc is not None else pis.nextGoal()
            if g is None:
                break
            yield self._convert.to_array(g)

    def goal_is_sampleable(self) -> bool:
        """Whether the goal can be sampled (a state, states or a sampleable region)."""
        goal = self.getProblemDefinition().getGoal()
        return goal is not None and goal.hasType(ob.GOAL_SAMPLEABLE_REGION)

    def goal_satisfied(self, q) -> bool:
        """The problem's goal test on one configuration."""
        goal = self.getProblemDefinition().getGoal()
        return goal.isSatisfied(self._convert.to_state(q, self._a))

    def add_solution(self, waypoints, approximate: bool = False, difference: float = 0.0):
        """Hand a path to the problem definition and return the matching status."""
        path = self._convert.array_to_path(self._si, waypoints)
        self.last_solution = (np.array(waypoints, dtype=np.float64), bool(approximate))
        self.getProblemDefinition().addSolutionPath(
            path, approximate, float(difference), self.getName()
        )
        return status(Status.APPROXIMATE_SOLUTION if approximate else Status.EXACT_SOLUTION)

    def input_status(self, starts, goals) -> ob.PlannerStatus | None:
        """INVALID_START / INVALID_GOAL when there is no valid start or goal, else None."""
        if not starts:
            ou.OMPL_ERROR(f"{self.getName()}: there are no valid initial states")
            return status(Status.INVALID_START)
        if not goals:
            ou.OMPL_ERROR(f"{self.getName()}: there are no valid goal states")
            return status(Status.INVALID_GOAL)
        return None

    # ------------------------------------------------------------------ reports
    @staticmethod
    def _zero_counters() -> dict:
        return dict(
            iterations=0,
            collision_checks=0,
            local_attempts=0,
            local_failures=0,
            metric_calls=0,
            metric_seconds=0.0,
            solve_seconds=0.0,
        )

    def _checks(self) -> int:
        """States checked so far by the validity checker, if it counts them (else 0)."""
        checker = self._si.getStateValidityChecker()
        inner = getattr(checker, "checker", checker)
        return int(getattr(inner, "checks", 0))

    @property
    def counters(self) -> dict:
        """Counters since the last ``clear()``.

        Iterations, collision checks, local-planner attempts and failures, metric calls,
        seconds in the metric and in ``solve``, and the size of the roadmap or trees.
        """
        nodes, edges, _, _ = self._graph()
        return {**self._counters, "graph_states": len(nodes), "graph_motions": len(edges)}

    def properties(self) -> dict[str, str]:
        """:attr:`counters` as OMPL benchmark properties (``"name TYPE"`` keys, str values).

        ``collision checks`` counts states checked by a validity checker that counts
        (``RobotValidityChecker`` does); OMPL's C++ checkers are not counted.
        """
        c = self.counters
        seed = {} if self.sampler_seed is None else {"sampler seed INTEGER": str(self.sampler_seed)}
        return {
            "iterations INTEGER": str(c["iterations"]),
            "collision checks INTEGER": str(c["collision_checks"]),
            "local planner attempts INTEGER": str(c["local_attempts"]),
            "local planner failures INTEGER": str(c["local_failures"]),
            "metric calls INTEGER": str(c["metric_calls"]),
            "metric time REAL": f"{c['metric_seconds']:.6f}",
            "graph states INTEGER": str(c["graph_states"]),
            "graph motions INTEGER": str(c["graph_motions"]),
            **seed,
        }

    def fillPlannerData(self, data: ob.PlannerData) -> None:  # noqa: N802 (OMPL style)
        """Add the roadmap or trees to ``data`` (vertices, edges, start and goal tags).

        Use this instead of ``getPlannerData`` (see the module docstring for why that one is
        not overridden). Edges carry their Euclidean length as weight.
        """
        nodes, edges, starts, goals = self._graph()
        starts, goals = set(starts), set(goals)
        states = [self._convert.to_state(q) for q in nodes]
        for i, s in enumerate(states):
            v = ob.PlannerDataVertex(s)
            if i in starts:
                data.addStartVertex(v)
            elif i in goals:
                data.addGoalVertex(v)
            else:
                data.addVertex(v)
        for i, j in edges:
            data.addEdge(int(i), int(j))
        data.decoupleFromPlanner()  # copy the states: ours are temporaries
        del states

    def planner_data(self) -> ob.PlannerData:
        """A new ``ob.PlannerData`` filled by :meth:`fillPlannerData`."""
        data = ob.PlannerData(self._si)
        self.fillPlannerData(data)
        return data


def solution_path(ss: og.SimpleSetup, dof: int) -> np.ndarray:
    """The waypoints (n, dof) of a SimpleSetup's solution path (empty if there is none)."""
    if not ss.haveSolutionPath():
        return np.empty((0, dof))
    return StateConverter(ss.getStateSpace()).path_to_array(ss.getSolutionPath())
