"""The workspace-resolution motion validator and the displacement bound behind it."""

import itertools

import numpy as np
import pytest
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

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


def _shape_points(shape) -> np.ndarray:
    """Points of a collision shape in its own frame, from the shape's own parameters.

    Corners of a box, the rims of a cylinder, the poles of a sphere, a mesh's vertices: the
    points of the shape that move farthest, or (rims) close to it.
    """
    kind = type(shape).__name__
    if kind == "Box":
        return np.array(list(itertools.product(*[(-h, h) for h in shape.halfSide])))
    if kind == "Sphere":
        return np.concatenate([np.eye(3), -np.eye(3)]) * shape.radius
    if kind in ("Cylinder", "Capsule"):
        t = np.linspace(0, 2 * np.pi, 32, endpoint=False)
        rim = np.column_stack([shape.radius * np.cos(t), shape.radius * np.sin(t)])
        ends = [shape.halfLength, -shape.halfLength]
        if kind == "Capsule":
            ends += [shape.halfLength + shape.radius, -shape.halfLength - shape.radius]
        return np.concatenate([np.column_stack([rim, np.full(len(t), z)]) for z in ends])
    if kind.startswith("BVHModel") or kind == "Convex":
        return np.asarray(shape.vertices())
    raise AssertionError(f"no reference points for a {kind}")


def _displacements(robot, geometries, a, b, steps=200):
    """How far the points of each geometry move along the line a -> b, by Pinocchio's own
    forward kinematics on ``a + t (b - a)`` (not the robot's batched kinematics)."""
    import pinocchio as pin

    data, gdata = robot.model.createData(), pin.GeometryData(robot.collision_model)
    objects = robot.collision_model.geometryObjects
    points = [_shape_points(objects[int(g)].geometry) for g in geometries]
    world = [[] for _ in geometries]
    for t in np.linspace(0.0, 1.0, steps):
        pin.updateGeometryPlacements(
            robot.model, data, robot.collision_model, gdata, robot.to_pinocchio(a + t * (b - a))
        )
        for n, g in enumerate(geometries):
            m = gdata.oMg[int(g)]
            world[n].append(points[n] @ m.rotation.T + m.translation)
    return np.array([np.linalg.norm(np.array(w) - w[0], axis=-1).max() for w in world])


def test_bound_exceeds_every_displacement_along_the_motion(any_robot, rng):
    """No point of any geometry moves farther than its row of the bound, nor than the bound."""
    robot = any_robot
    bound = DisplacementBound(robot)
    moving = [k for k, g in enumerate(robot.collision_model.geometryObjects) if g.parentJoint]
    assert bound.weights.shape == (len(moving), robot.dof)
    assert list(bound.geometries) == moving
    for scale in (0.02, 0.3, 1.0):
        q1 = robot.sample_uniform(8, rng)
        q2 = np.clip(q1 + scale * (robot.sample_uniform(8, rng) - q1), robot.lower, robot.upper)
        limits = bound(q1, q2)
        for a, b, limit in zip(q1, q2, limits):
            moved = _displacements(robot, bound.geometries, a, b)
            rows = bound.weights @ np.abs(b - a)  # each geometry's own bound
            assert np.all(moved <= rows * (1 + 1e-9) + 1e-12)
            assert limit == pytest.approx(rows.max())
            assert moved.max() >= 0.05 * limit  # and it is not vacuous


def test_bound_of_rigid_body_motions(lshape):
    bound = DisplacementBound(lshape)
    radius = bound.weights[:, 3].max()  # over the two bars
    # the farthest point of the L from its centre of mass, from the paper's dimensions: bars
    # [0, 0.4] × [0, 0.1] and [0, 0.1] × [0.1, 0.6], 10 cm deep; volumes 0.004 and 0.005 m³
    com = (0.004 * np.array([0.2, 0.05]) + 0.005 * np.array([0.05, 0.35])) / 0.009
    farthest = np.linalg.norm([0.0 - com[0], 0.6 - com[1], 0.05])
    assert radius == pytest.approx(farthest)
    q = np.zeros(6)
    assert bound(q, q + [0.3, 0, 0, 0, 0, 0]) == pytest.approx(0.3)
    assert bound(q, q + [0, 0, 0, 0.5, 0, 0]) == pytest.approx(0.5 * farthest)
    # a translation moves every point by its length: the bound is exact there
    assert _displacements(lshape, bound.geometries, q, q + [0.3, 0.4, 0, 0, 0, 0]) == (
        pytest.approx([0.5, 0.5])
    )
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
    ou.RNG.setSeed(3)
    # stop after a number of collision checks, not a time: the same on any machine
    assert ss.solve(ob.PlannerTerminationCondition(lambda: ss.checker.checks > 200_000))
    assert ss.haveExactSolutionPath()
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
