import functools

import numpy as np
import pytest
import torch
from ompl import base as ob

import sv_planning as sv


@pytest.fixture(autouse=True)
def _seeded_global_rngs():
    """Every test starts from the same global torch and numpy random state: a test that draws
    from them (torch.rand, a network's initialisation) gets the same numbers on every run."""
    torch.manual_seed(0)
    np.random.seed(0)


@functools.cache
def _robot(name):
    return sv.load_robot(name)


@pytest.fixture(params=["lshape", "iiwa14", "panda"])
def any_robot(request):
    return _robot(request.param)


@pytest.fixture
def lshape():
    return _robot("lshape")


@pytest.fixture
def panda():
    return _robot("panda")


@pytest.fixture
def iiwa14():
    return _robot("iiwa14")


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


#: iterations after which `by_count` stops our planners
ITERATIONS = 3000


@pytest.fixture
def by_count(monkeypatch):
    """Our planners stop after ITERATIONS iterations, not at a time limit: alike on any machine.

    For the commands that take only ``--time``. OMPL's own planners keep the time limit.
    Returns the names of our planners, one per solve, in order.
    """
    from sv_planning.planning.planner import MetricPlanner

    solve = MetricPlanner.solve
    seen = []

    def solve_by_count(self, ptc):
        seen.append(self.getName())
        stop = ob.PlannerTerminationCondition(lambda: self.counters["iterations"] >= ITERATIONS)
        return solve(self, stop)

    monkeypatch.setattr(MetricPlanner, "solve", solve_by_count)
    return seen
