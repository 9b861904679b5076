"""The workspace-resolution motion validator and the displacement bound behind it."""

import numpy as np
import pytest
from ompl import geometric as og

from sv_planning.errors import PlanningError
from sv_planning.planning import (
    Box,
    CollisionChecker,
    DisplacementBound,
    Pose,
    Scene,
    WorkspaceMotionValidator,
    generate_problem,
    make_setup,
)
from sv_planning.planning.motion import _check_order

WALL = Scene((Box("wall", Pose((0.0, 0.0, 0.0)), size=(0.1, 3.0, 3.0)),), name="wall")


def test_bound_exceeds_every_displacement_along_the_motion(any_robot, rng):
    """No corner of any geometry's bounding box (so no point of it) moves farther than the bound."""
    robot = any_robot
    bound = DisplacementBound(robot)
    moving = [k for k, g in enumerate(robot.collision_model.geometryObjects) if g.parentJoint]
    assert bound.weights.shape == (len(moving), robot.dof)
    assert list(bound.geometries) == moving
    for scale in (0.02, 0.3, 1.0):
        q1 = robot.sample_uniform(20, rng)
        q2 = np.clip(q1 + scale * (robot.sample_uniform(20, rng) - q1), robot.lower, robot.upper)
        limits = bound(q1, q2)
        for a, b, limit in zip(q1, q2, limits):
            path = robot.interpolate(a, b, 200)[0]
            pts = bound.corner_positions(path)
            moved = np.linalg.norm(pts - pts[:1], axis=-1).max()
            assert moved <= limit * (1 + 1e-9)
            assert moved >= 0.05 * limit  # and it is not vacuous


def test_bound_of_rigid_body_motions(lshape):
    bound = DisplacementBound(lshape)
    radius = bound.weights[:, 3].max()  # over the two bars
    # the farthest corner of the L from its centre of mass
    corners = bound.corner_positions(np.zeros(6))[0].reshape(-1, 3)
    assert radius == pytest.approx(np.linalg.norm(corners, axis=1).max())
    q = np.zeros(6)
    assert bound(q, q + [0.3, 0, 0, 0, 0, 0]) == pytest.approx(0.3)
    assert bound(q, q + [0, 0, 0, 0.5, 0, 0]) == pytest.approx(0.5 * radius)
    assert bound(np.zeros((2, 6)), np.eye(6)[:2]).shape == (2,)


def test_arm_weights_fall_along_the_chain(iiwa14):
    w = DisplacementBound(iiwa14).weights.max(axis=0)
    assert np.all(np.diff(w) < 0)  # the first joint moves the most, the last the least
    assert 0.9 < w[0] < 1.5  # about the arm's reach


def test_checks_are_spaced_by_the_resolution(lshape):
    ss = make_setup(lshape, workspace_resolution=0.02)
    mv = ss.motion_validator
    si = ss.getSpaceInformation()
    a = np.array([-1.0, 0.5, 0, 0, 0, 0])
    for delta, segments in (([0.5, 0, 0, 0, 0, 0], 25), ([0.005, 0, 0, 0, 0, 0], 1)):
        before = ss.checker.checks
        assert si.checkMotion(ss.state(a), ss.state(a + delta))  # OMPL calls the validator
        assert mv.segment_count(a, a + delta) == segments
        assert ss.checker.checks - before == segments
    # a rotation as long in C-space as a translation moves the L less, so it is cheaper
    turn = np.array([0, 0, 0, 0.5, 0, 0])
    shift = np.array([0.5, 0, 0, 0, 0, 0])
    assert mv.segment_count(a, a + turn) < 0.5 * mv.segment_count(a, a + shift)
    assert mv.checked == 2 and mv.invalid == 0


def test_finds_a_thin_wall_in_the_middle(lshape):
    # the wall is 10 cm thick; the motion crosses it and both ends are free
    ss = make_setup(lshape, WALL, workspace_resolution=0.05)
    a, b = np.array([-1.0, 0, 0, 0, 0, 0]), np.array([1.0, 0, 0, 0, 0, 0])
    si = ss.getSpaceInformation()
    assert ss.is_valid(a) and ss.is_valid(b)
    before = ss.checker.checks
    assert not si.checkMotion(ss.state(a), ss.state(b))
    assert ss.checker.checks - before <= 3  # the end, then the midpoint: in the wall
    assert ss.motion_validator.invalid == 1
    # with δ wider than the wall and the body, a motion can jump it, as a coarse C-space
    # validator can: the resolution is the user's promise
    coarse = make_setup(lshape, WALL, workspace_resolution=2.0)
    assert coarse.motion_validator.segment_count(a, b) == 1


def test_check_order_is_midpoints_first():
    assert _check_order(1).size == 0
    assert list(_check_order(8) * 8) == [4, 2, 6, 1, 3, 5, 7]
    for n in (2, 9, 100):
        assert sorted(np.round(_check_order(n) * n).astype(int)) == list(range(1, n))


def test_ompl_planner_solves_with_it(lshape):
    problem = generate_problem(lshape, "window", seed=0)
    ss = make_setup(lshape, problem, workspace_resolution=0.02)
    ss.setPlanner(og.RRTConnect(ss.getSpaceInformation()))
    assert ss.solve(10.0)
    assert ss.motion_validator.checked > 0
    path = ss.solution()
    checker = CollisionChecker(lshape, problem.scene)
    mv = ss.motion_validator
    for a, b in zip(path[:-1], path[1:]):  # each segment holds at the validator's own spacing
        n = mv.segment_count(a, b)
        assert checker.valid(lshape.interpolate(a, b, n)[0]).all()


@pytest.mark.parametrize("bad", [0, -0.01, float("nan"), float("inf"), "1cm"])
def test_bad_resolution(lshape, bad):
    with pytest.raises(PlanningError, match="workspace resolution"):
        make_setup(lshape, workspace_resolution=bad)


def test_validator_checks_the_space(lshape, panda):
    ss = make_setup(lshape)
    with pytest.raises(PlanningError, match="6 dimensions, panda has 7"):
        WorkspaceMotionValidator(ss.getSpaceInformation(), CollisionChecker(panda), 0.01)
