"""`SVStateSpace`: a ``RealVectorStateSpace`` whose Python ``distance`` is SV′.

Read this first: OMPL 2.0's ``StateSpace.distance`` has no trampoline in the nanobind
bindings, so the override is seen only by Python code that calls ``space.distance(a, b)``.
OMPL's C++ planners (``og.RRTConnect``, ``og.PRM``, ...) and ``SpaceInformation.distance``
keep using the Euclidean distance, silently. To plan with SV′, use our planners
(``register_metric(ss, SVDistance(model))``) or :class:`SVMotionCostObjective`.
"""

from __future__ import annotations

import numpy as np
from ompl import base as ob

from .metric import SVDistance


class SVStateSpace(ob.RealVectorStateSpace):
    """A real-vector space with the model's bounds, whose Python ``distance`` is SV′.

    Args:
        model: an :class:`~sv_planning.learn.SVModel`; its dof and bounds shape the space.

    Attributes:
        metric: the :class:`SVDistance` behind ``distance``.
    """

    def __init__(self, model):
        super().__init__(model.dof)
        self.metric = SVDistance(model)
        bounds = ob.RealVectorBounds(model.dof)
        for i in range(model.dof):
            bounds.setLow(i, float(model.lower[i]))
            bounds.setHigh(i, float(model.upper[i]))
        self.setBounds(bounds)
        self._n = model.dof

    def distance(self, s1: ob.State, s2: ob.State) -> float:
        """SV′ between two states, in m³ (Python callers only; see the module docstring)."""
        get = self.getValueAddressAtIndex
        a = np.array([get(s1, i) for i in range(self._n)])
        b = np.array([get(s2, i) for i in range(self._n)])
        return self.metric.distance(a, b)
