import pytest
from ompl import base as ob
from ompl import util as ou


@pytest.fixture(autouse=True)
def _quiet_ompl():
    ou.setLogLevel(ou.LOG_NONE)
    yield
    ou.setLogLevel(ou.LOG_WARN)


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
