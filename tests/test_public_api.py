import sv_planning as sv


def test_public_names_import_from_the_package():
    for name in sv.__all__:
        assert getattr(sv, name) is not None, name


def test_explicit_and_one_line_registration():
    robot = sv.load_robot("panda")
    problem = sv.generate_problem(robot, "table", seed=0)
    model = sv.load_pretrained("panda", "fast")
    ss = sv.make_setup(robot, problem)
    ss.setPlanner(sv.PRM(ss.getSpaceInformation(), metric=sv.SVDistance(model)))
    assert ss.solve(10.0)
    ss = sv.make_setup(robot, problem)
    planner = sv.register_metric(ss, sv.SVDistance(model))
    assert isinstance(planner, sv.PRM)
    assert ss.solve(10.0) and ss.haveExactSolutionPath()
