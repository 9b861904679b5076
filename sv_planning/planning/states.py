"""Conversions between OMPL states and numpy configurations, done at the edge only.

What the bindings do (OMPL 2.0.1, nanobind), measured:

- A state allocated from Python (``space.allocState()``) is a ``RealVectorStateType`` and can
  be indexed, but a state that C++ allocated and Python never saw (the clones inside a
  ``ProblemDefinition`` that ``ompl.tools.Benchmark`` copies) reaches Python as a plain
  ``ob.State``, which cannot be indexed. ``space.getValueAddressAtIndex(state, i)`` and
  ``space.copyFromReals(state, values)`` work for both (about 0.15 µs a call), so this module
  uses those. Both crash when the space has not been set up (``space.setup()``), which
  :class:`StateConverter` therefore does first.
- ``ProblemDefinition.getStartState(i)`` hands Python a pointer that Python later frees a second
  time (a crash at exit); read starts and goals through ``Planner.getPlannerInputStates()``
  (``nextStart()``/``nextGoal()``) instead, which also skips invalid ones as OMPL planners do.
"""

from __future__ import annotations

import numpy as np
from ompl import base as ob
from ompl import geometric as og

from ..errors import ConfigurationError


class StateConverter:
    """Copies values between OMPL states of a real-vector space and float64 arrays."""

    def __init__(self, space: ob.StateSpace):
        # getValueAddressAtIndex and copyFromReals read tables that StateSpace::setup()
        # builds; before it they crash, so set the space up here (it may be done again).
        try:
            space.setup()
        except RuntimeError as exc:
            raise ConfigurationError(f"the state space cannot be set up: {exc}") from exc
        self.space = space
        self.dof = int(space.getDimension())
        self._get = space.getValueAddressAtIndex
        self._range = range(self.dof)

    def to_array(self, state: ob.State) -> np.ndarray:
        """The configuration (dof,) held by ``state``."""
        get = self._get
        return np.array([get(state, i) for i in self._range])

    def to_state(self, q, state: ob.State | None = None) -> ob.State:
        """Write ``q`` (dof,) into ``state`` (a new one when None) and return it."""
        if state is None:
            state = self.space.allocState()
        values = np.asarray(q, dtype=np.float64).reshape(-1)
        if values.shape != (self.dof,):
            raise ConfigurationError(
                f"a state of this space has {self.dof} values, got shape {np.shape(q)}"
            )
        self.space.copyFromReals(state, values.tolist())
        return state

    def path_to_array(self, path: og.PathGeometric) -> np.ndarray:
        """The waypoints of a geometric path, (n, dof)."""
        n = path.getStateCount()
        out = np.empty((n, self.dof))
        for k in range(n):
            out[k] = self.to_array(path.getState(k))
        return out

    def array_to_path(self, si: ob.SpaceInformation, waypoints) -> og.PathGeometric:
        """A geometric path through ``waypoints`` (n, dof)."""
        path = og.PathGeometric(si)
        scratch = si.allocState()
        for q in np.atleast_2d(np.asarray(waypoints, dtype=np.float64)):
            path.append(self.to_state(q, scratch))  # append copies the state
        return path
