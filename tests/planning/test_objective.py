import numpy as np
import pytest
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou
from planning_helpers import anisotropic_model, toy_setup

from sv_planning.errors import MetricError
from sv_planning.planning import StateConverter, SVMotionCostObjective, SVStateSpace, path_sv


def _rrtstar_path_sv(model, objective: str, seed: int, budget: int = 3000) -> float:
    ou.RNG.setSeed(seed)
    ss = toy_setup(start=(-0.6, -0.9), goal=(0.6, 0.9))
    si = ss.getSpaceInformation()
    if objective == "sv":
        ss.setOptimizationObjective(SVMotionCostObjective(si, model))
    else:
        ss.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    ss.setPlanner(og.RRTstar(si))
    checker = si.getStateValidityChecker()
    # stop after a number of collision checks, not a time: the same on any machine
    assert ss.solve(ob.PlannerTerminationCondition(lambda: checker.checks > budget))
    path = StateConverter(ss.getStateSpace()).path_to_array(ss.getSolutionPath())
    return path_sv(model, path)


def test_rrtstar_with_sv_cost_finds_lower_sv_paths():
    # SV′ grows exponentially with the motion, so short motions (and little y) are cheap:
    # the shortest path is not the one of least SV′
    model = anisotropic_model([1.0, 3.0], log=True)
    sv_paths = [_rrtstar_path_sv(model, "sv", seed) for seed in (1, 2, 3)]
    length_paths = [_rrtstar_path_sv(model, "length", seed) for seed in (1, 2, 3)]
    assert np.mean(sv_paths) < np.mean(length_paths)


def test_objective_costs_and_checks():
    model = anisotropic_model([1.0, 2.0])
    ss = toy_setup()
    si = ss.getSpaceInformation()
    obj = SVMotionCostObjective(si, model)
    c = StateConverter(si.getStateSpace())
    a, b = c.to_state([0.0, 0.0]), c.to_state([0.5, 0.25])
    # the model's closed form: 0.01 + 1 |Δx| + 2 |Δy| (half-ranges 1), both ways
    assert obj.motionCost(a, b).value() == pytest.approx(0.01 + 0.5 + 2 * 0.25, rel=1e-5)
    assert obj.motionCost(b, a).value() == pytest.approx(1.01, rel=1e-5)
    assert obj.stateCost(a).value() == obj.identityCost().value()
    with pytest.raises(MetricError, match="3-dimensional"):
        SVMotionCostObjective(si, anisotropic_model([1.0, 1.0, 1.0]))


def test_sv_state_space_distance_is_python_only():
    model = anisotropic_model([1.0, 2.0])
    space = SVStateSpace(model)
    assert isinstance(space, ob.RealVectorStateSpace)
    c = StateConverter(space)
    a, b = c.to_state([0.0, 0.0]), c.to_state([0.0, 0.5])
    assert space.distance(a, b) == pytest.approx(1.01, rel=1e-5)
    si = ob.SpaceInformation(space)
    assert si.distance(a, b) == pytest.approx(0.5)  # C++ still sees the Euclidean distance
