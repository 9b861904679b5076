import inspect
import types

import pytest

import sv_planning as sv

PACKAGES = [sv, sv.robots, sv.sweep, sv.learn, sv.planning]


@pytest.mark.parametrize("package", PACKAGES, ids=lambda p: p.__name__)
def test_all_lists_the_public_names_of_each_package(package):
    names = package.__all__
    assert len(names) == len(set(names)), "a name listed twice"
    for name in names:
        assert hasattr(package, name), name
    # every public class or function of ours the package holds is listed, and documented
    ours = {
        name
        for name, value in vars(package).items()
        if not name.startswith("_")
        and not isinstance(value, types.ModuleType)
        and getattr(value, "__module__", "").startswith("sv_planning")
    }
    assert ours <= set(names), sorted(ours - set(names))
    for name in names:
        value = getattr(package, name)
        if inspect.isclass(value) or inspect.isfunction(value):
            assert inspect.getdoc(value), f"{package.__name__}.{name} has no docstring"


def test_top_level_names_are_the_subpackages_own():
    homes = PACKAGES[1:] + [sv.errors]
    for name in sv.__all__:
        home = [p for p in homes if name in getattr(p, "__all__", vars(p))]
        assert home, f"{name} is not public in any subpackage"
        assert all(getattr(p, name) is getattr(sv, name) for p in home), name
    errors = [getattr(sv, n) for n in sv.__all__ if n.endswith("Error")]
    assert len(errors) >= 4 and all(issubclass(e, sv.SVPlanningError) for e in errors)
    assert issubclass(sv.SVPlanningError, Exception)


def test_explicit_and_one_line_registration():
    robot = sv.load_robot("panda")
    problem = sv.generate_problem(robot, "table", seed=0)
    model = sv.load_pretrained("panda", "fast")
    ss = sv.make_setup(robot, problem)
    explicit = sv.PRM(ss.getSpaceInformation(), metric=sv.SVDistance(model), seed=0)
    ss.setPlanner(explicit)
    assert ss.solve(_by_count(explicit)) and ss.haveExactSolutionPath()
    assert explicit.metric.calls > 0  # the metric given is the one asked
    ss = sv.make_setup(robot, problem)
    planner = sv.register_metric(ss, sv.SVDistance(model), seed=0)
    assert isinstance(planner, sv.PRM) and ss.getPlanner() is planner
    assert planner.getName() == "PRM[sv]"
    assert ss.solve(_by_count(planner)) and ss.haveExactSolutionPath()
    assert planner.metric.calls > 0


def _by_count(planner, iterations=2000):
    """Stop after a number of iterations, not a time: the same on any machine."""
    from ompl import base as ob

    return ob.PlannerTerminationCondition(lambda: planner.counters["iterations"] >= iterations)
