"""`SVMotionCostObjective`: OMPL optimisation with SV′ as the cost of each motion.

For OMPL's optimal planners (``og.RRTstar``, ``og.PRMstar`` excepted, ...): the cost of a
path is the sum over its motions of the network's SV′, and a state costs nothing
(``stateCost`` is the identity). OMPL calls ``motionCost`` once per pair (about a microsecond
to cross into Python plus one small forward pass), so RRT* with this objective runs many times
fewer iterations per second than with path length. Not for ``og.PRM``/``og.PRMstar``: their
roadmap thread was seen to deadlock with a Python objective.
"""

from __future__ import annotations

from ompl import base as ob

from ..errors import MetricError
from .states import StateConverter


class SVMotionCostObjective(ob.OptimizationObjective):
    """Path cost = Σ SV′(s_i, s_i+1) in m³.

    Args:
        si: the SpaceInformation.
        model: an :class:`~sv_planning.learn.SVModel` for the space's robot.

    Attributes:
        calls: ``motionCost`` evaluations so far.
    """

    def __init__(self, si: ob.SpaceInformation, model):
        super().__init__(si)
        dim = si.getStateSpace().getDimension()
        if getattr(model, "dof", None) != dim:
            raise MetricError(
                f"the model is for {getattr(model, 'dof', '?')}-dimensional configurations, "
                f"the state space has {dim}"
            )
        self.model = model
        self.calls = 0
        self._convert = StateConverter(si.getStateSpace())
        self.setCostThreshold(ob.Cost(0.0))  # SV′ > 0: never satisfied, optimise until stopped

    def getDescription(self) -> str:  # noqa: N802 (OMPL's name)
        """Shown in OMPL's logs."""
        return "swept volume (SV')"

    def stateCost(self, state: ob.State) -> ob.Cost:  # noqa: N802
        """States cost nothing: the identity cost."""
        return self.identityCost()

    def motionCost(self, s1: ob.State, s2: ob.State) -> ob.Cost:  # noqa: N802
        """SV′ of the straight motion from ``s1`` to ``s2``."""
        self.calls += 1
        q1, q2 = self._convert.to_array(s1), self._convert.to_array(s2)
        return ob.Cost(float(self.model.predict(q1, q2)[0]))
