import numpy as np
import pytest
from ompl import geometric as og

from sv_planning.errors import ConfigurationError, PlanningError, SceneError
from sv_planning.planning import (
    Box,
    CollisionChecker,
    PlanningProblem,
    Pose,
    Scene,
    available_scenes,
    generate_problem,
    make_setup,
    write_scene,
)

WALL = Scene((Box("wall", Pose((0.0, 0.0, 0.0)), size=(0.1, 3.0, 3.0)),), name="wall")


def test_validity_and_conversions(lshape):
    ss = make_setup(lshape, WALL)
    assert isinstance(ss, og.SimpleSetup)
    free = np.array([-1.0, 0, 0, 0, 0, 0])
    assert ss.is_valid(free) and not ss.is_valid(np.zeros(6))
    si = ss.getSpaceInformation()
    state = ss.state(free)
    assert si.isValid(state) and not si.isValid(ss.state(np.zeros(6)))
    assert ss.convert.to_array(state) == pytest.approx(free)
    assert not si.checkMotion(ss.state(free), ss.state(-free))
    assert ss.checker.checks > 0
    bounds = ss.getStateSpace().getBounds()
    assert list(bounds.low) == pytest.approx(lshape.lower)


def test_self_collision_without_scene(iiwa14):
    checker = CollisionChecker(iiwa14)
    valid = checker.valid(iiwa14.sample_uniform(300, 1))
    assert valid.any() and not valid.all()  # the arm can hit itself


def test_scene_from_file_and_problem(lshape, tmp_path):
    path = write_scene(WALL, tmp_path / "wall.yaml")
    start, goal = np.array([-1.0, 0, 0, 0, 0, 0]), np.array([1.0, 0, 0, 0, 0, 0])
    ss = make_setup(lshape, path, start=start, goal=goal)
    assert len(ss.scene) == 1
    ss2 = make_setup(lshape, PlanningProblem(WALL, start, goal, "lshape"))
    assert ss2.getProblemDefinition().getStartStateCount() == 1


def test_setup_errors(lshape, panda, tmp_path):
    with pytest.raises(SceneError, match="scene file not found"):
        make_setup(lshape, tmp_path / "missing.yaml")
    with pytest.raises(PlanningError, match="resolution"):
        make_setup(lshape, WALL, resolution=0)
    with pytest.raises(PlanningError, match="both start and goal"):
        make_setup(lshape, WALL, start=np.zeros(6))
    with pytest.raises(PlanningError, match="for 'lshape', not for 'panda'"):
        make_setup(panda, PlanningProblem(WALL, np.zeros(6), np.zeros(6), "lshape"))
    with pytest.raises(ConfigurationError, match="outside the bounds"):
        make_setup(lshape, WALL, start=np.full(6, 5.0), goal=np.zeros(6))


@pytest.mark.parametrize("robot_name", ["lshape", "iiwa14", "panda"])
def test_generators_are_seeded_and_valid(robot_name, request):
    robot = request.getfixturevalue(robot_name)
    for name in available_scenes(robot):
        a = generate_problem(robot, name, seed=3)
        b = generate_problem(robot, name, seed=3)
        c = generate_problem(robot, name, seed=4)
        assert a.start == pytest.approx(b.start) and a.goal == pytest.approx(b.goal)
        assert [o.pose for o in a.scene] == [o.pose for o in b.scene]
        assert [o.pose for o in a.scene] != [o.pose for o in c.scene]
        checker = CollisionChecker(robot, a.scene)
        assert checker.is_valid(a.start) and checker.is_valid(a.goal), name
        assert len(a.scene) >= 4


def test_window_puts_start_and_goal_on_either_side(lshape):
    p = generate_problem(lshape, "window", seed=0)
    wall_x = p.scene.obstacles[0].pose.position[0]
    assert p.start[0] < wall_x < p.goal[0]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_narrow_window_takes_the_l_shape_only_along_its_long_bar(lshape, seed):
    from sv_planning.robots.lshape import centre_of_mass

    p = generate_problem(lshape, "narrow", seed=seed)
    above, below, left, right = p.scene.obstacles
    wall_x = above.pose.position[0]
    assert p.start[0] < wall_x < p.goal[0]
    top = above.pose.position[2] - above.size[2] / 2
    bottom = below.pose.position[2] + below.size[2] / 2
    side = top - bottom
    assert 0.46 <= side <= 0.52  # wider than the short bar (0.4), narrower than the L (0.6)
    z0 = (top + bottom) / 2
    y0 = (left.pose.position[1] - left.size[1] / 2 + right.pose.position[1] + right.size[1] / 2) / 2
    checker = CollisionChecker(lshape, p.scene)
    cx, cy = centre_of_mass()[:2]
    # yaw -90°: the long bar (body y) along +x, the short bar (body x) across the window
    # in y, and the short bar inside the wall's 10 cm
    through = np.array([wall_x + cy - 0.05, y0 + (0.4 / 2 - cx), z0, -np.pi / 2, 0.0, 0.0])
    assert checker.is_valid(through)
    # pitch 90°: the L's face towards the passage, 0.6 m across: it does not fit
    for dy in (-0.05, 0.0, 0.05):
        face_on = np.array([wall_x, y0 + dy, z0, 0.0, np.pi / 2, 0.0])
        assert not checker.is_valid(face_on)


def test_windows_puts_start_and_goal_beyond_both_walls(lshape):
    p = generate_problem(lshape, "windows", seed=1)
    walls = sorted({o.pose.position[0] for o in p.scene.obstacles})
    assert len(walls) == 2 and walls[1] - walls[0] > 0.7
    assert p.start[0] < walls[0] and p.goal[0] > walls[1]


@pytest.mark.parametrize("robot_name", ["panda", "iiwa14"])
@pytest.mark.parametrize("name", ["bookshelf", "box_pick", "table_under_pick"])
def test_pick_problems_put_the_tool_in_their_regions(robot_name, name, request):
    from sv_planning.planning.generators import generate_scene, tool_points

    robot = request.getfixturevalue(robot_name)
    p = generate_problem(robot, name, seed=2)
    for redraw in range(8):  # the scene generate_problem settled on
        scene, hints = generate_scene(robot, name, seed=2, redraw=redraw)
        if [o.pose for o in scene] == [o.pose for o in p.scene]:
            break
    start, goal = tool_points(robot, np.stack([p.start, p.goal]))
    assert hints["start_region"](start[None])[0] and hints["goal_region"](goal[None])[0]
    assert not hints["goal_region"](start[None])[0]  # the tool must move between regions
    if name == "box_pick":  # deep in the box: below the rim of the walls
        rim = max(o.pose.position[2] + o.size[2] / 2 for o in p.scene.obstacles)
        assert goal[2] < rim - 0.09 < start[2]


def test_unknown_scene(panda):
    with pytest.raises(SceneError, match="built-in scenes: table, shelf, cage, box"):
        generate_problem(panda, "kitchen")
