"""DisplacementBound and WorkspaceMotionValidator: attributes, a prismatic link, the answers."""

import numpy as np
import pytest

from sv_planning.errors import PlanningError
from sv_planning.planning import (
    CollisionChecker,
    DisplacementBound,
    WorkspaceMotionValidator,
    make_setup,
)
from sv_planning.planning.motion import _check_order, check_workspace_resolution

INERTIA = '<inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial>'


def _urdf(tmp_path, name, body):
    path = tmp_path / f"{name}.urdf"
    path.write_text(f'<robot name="{name}">{body}</robot>')
    from sv_planning import load_robot

    return load_robot(path)


def _slider_arm(tmp_path):
    """A revolute base, then a prismatic joint sliding a box out along x by up to 1 m."""
    return _urdf(
        tmp_path,
        "slider",
        f"""<link name="base"/>
        <link name="arm">{INERTIA}</link>
        <link name="tip"><collision><geometry><box size="0.2 0.2 0.2"/></geometry></collision>{INERTIA}</link>
        <joint name="turn" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
          <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
        <joint name="slide" type="prismatic"><parent link="arm"/><child link="tip"/><axis xyz="1 0 0"/>
          <origin xyz="0.5 0 0"/><limit lower="0" upper="1" effort="1" velocity="1"/></joint>""",
    )


def _moved(robot, geometry, a, b, steps=400):
    """How far the corners of one box geometry move along a -> b, by Pinocchio."""
    import itertools

    import pinocchio as pin

    obj = robot.collision_model.geometryObjects[geometry]
    corners = np.array(list(itertools.product(*[(-h, h) for h in obj.geometry.halfSide])))
    data, gdata = robot.model.createData(), pin.GeometryData(robot.collision_model)
    seen = []
    for t in np.linspace(0.0, 1.0, steps):
        pin.updateGeometryPlacements(
            robot.model, data, robot.collision_model, gdata, robot.to_pinocchio(a + t * (b - a))
        )
        m = gdata.oMg[geometry]
        seen.append(corners @ m.rotation.T + m.translation)
    seen = np.array(seen)
    return float(np.linalg.norm(seen - seen[0], axis=-1).max())


def test_a_prismatic_link_lengthens_the_lever_of_the_joint_before_it(tmp_path):
    robot = _slider_arm(tmp_path)
    bound = DisplacementBound(robot)
    assert bound.names == ("tip_0",) and list(bound.geometries) == [0]
    # turning: the box's centre can be 0.5 + 1 m from the axis, its corners 0.1·√3 farther
    lever = 0.5 + 1.0 + 0.1 * np.sqrt(3)
    np.testing.assert_allclose(bound.weights, [[lever, 1.0]])
    out = np.array([0.0, 1.0])  # slid all the way out
    turn = np.array([1.0, 1.0])
    moved = _moved(robot, 0, out, turn)
    assert moved <= bound(out, turn) == pytest.approx(lever)
    assert moved > 0.9 * lever  # the bound is nearly tight here
    # sliding moves every point by the slide
    assert (
        _moved(robot, 0, np.zeros(2), out)
        == pytest.approx(bound(np.zeros(2), out))
        == pytest.approx(1.0)
    )


def test_geometry_fixed_to_the_world_is_left_out(tmp_path):
    robot = _urdf(
        tmp_path,
        "post",
        f"""<link name="base"><collision><geometry><box size="1 1 1"/></geometry></collision>{INERTIA}</link>
        <link name="arm"><collision><origin xyz="0.3 0 0"/><geometry><box size="0.2 0.2 0.2"/></geometry></collision>{INERTIA}</link>
        <joint name="turn" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
          <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>""",
    )
    bound = DisplacementBound(robot)
    assert bound.names == ("arm_0",) and list(bound.geometries) == [1]
    assert bound.weights.shape == (1, 1) and bound.corners.shape == (1, 8, 3)
    np.testing.assert_allclose(bound.weights, [[np.linalg.norm([0.4, 0.1, 0.1])]])
    still = _urdf(
        tmp_path,
        "still",
        f"""<link name="base"><collision><geometry><box size="1 1 1"/></geometry></collision>{INERTIA}</link>
        <link name="arm">{INERTIA}</link>
        <joint name="turn" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
          <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>""",
    )
    with pytest.raises(PlanningError, match="still has no moving collision geometry"):
        DisplacementBound(still)


def test_attributes_are_read_only_and_corners_are_the_boxes(lshape):
    bound = DisplacementBound(lshape)
    objects = lshape.collision_model.geometryObjects
    assert bound.names == tuple(objects[int(g)].name for g in bound.geometries)
    assert bound.robot is lshape
    for g, corners in zip(bound.geometries, bound.corners):
        h = objects[int(g)].geometry.halfSide
        assert {tuple(np.round(c, 12)) for c in corners} == {
            (sx * h[0], sy * h[1], sz * h[2]) for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)
        }
    with pytest.raises(ValueError):
        bound.weights[0, 0] = 0.0
    with pytest.raises(ValueError):
        bound.corners[0, 0, 0] = 0.0


def test_corner_positions_are_pinocchios(any_robot, rng):
    import pinocchio as pin

    robot = any_robot
    bound = DisplacementBound(robot)
    q = robot.sample_uniform(2, rng)
    pos = bound.corner_positions(q)
    assert pos.shape == (2, len(bound.geometries), 8, 3)
    assert bound.corner_positions(q[0]).shape == (1, len(bound.geometries), 8, 3)
    data, gdata = robot.model.createData(), pin.GeometryData(robot.collision_model)
    for n in range(2):
        pin.updateGeometryPlacements(
            robot.model, data, robot.collision_model, gdata, robot.to_pinocchio(q[n])
        )
        for i, g in enumerate(bound.geometries):
            m = gdata.oMg[int(g)]
            np.testing.assert_allclose(
                pos[n, i], bound.corners[i] @ m.rotation.T + m.translation, atol=1e-12
            )


def test_bound_of_one_motion_is_a_float_of_many_an_array(lshape):
    bound = DisplacementBound(lshape)
    q = np.zeros(6)
    one = bound(q, q + [0.3, 0, 0, 0, 0, 0])
    assert type(one) is float and one == pytest.approx(0.3)
    assert bound(q, q - [0, 0.2, 0, 0, 0, 0]) == pytest.approx(0.2)  # a distance: either way
    many = bound(np.zeros((3, 6)), np.diag([0.1, 0.2, 0.3, 0, 0, 0])[:3])
    assert many.shape == (3,)
    np.testing.assert_allclose(many, [0.1, 0.2, 0.3])
    # the largest over the geometries, each row times the coordinate changes
    d = np.array([0.1, -0.2, 0.05, 0.3, -0.1, 0.2])
    assert bound(q, d) == pytest.approx((bound.weights @ np.abs(d)).max())


@pytest.mark.parametrize("good, value", [(0.02, 0.02), (1, 1.0), (np.float64(0.5), 0.5)])
def test_workspace_resolution_as_a_float(good, value):
    out = check_workspace_resolution(good)
    assert out == value and type(out) is float


@pytest.mark.parametrize("bad", [0, 0.0, -0.01, float("nan"), float("inf"), "1cm", None, [0.1]])
def test_bad_workspace_resolution_is_named(bad):
    with pytest.raises(
        PlanningError,
        match=rf"workspace resolution must be a positive number of metres, got {bad!r}"[:60],
    ):
        check_workspace_resolution(bad)


def test_check_order_small_cases():
    assert list(_check_order(2) * 2) == [1]
    assert list(np.round(_check_order(3) * 3)) == [1, 2]
    assert list(np.round(_check_order(4) * 4)) == [2, 1, 3]
    assert list(np.round(_check_order(5) * 5)) == [2, 1, 3, 4]
    assert not _check_order(6).flags.writeable


def test_validator_attributes_and_segments(lshape):
    ss = make_setup(lshape, workspace_resolution=0.05)
    mv = ss.motion_validator
    assert isinstance(mv, WorkspaceMotionValidator)
    assert mv.resolution == 0.05 and isinstance(mv.bound, DisplacementBound)
    assert (mv.checked, mv.invalid) == (0, 0)
    a = np.zeros(6)
    for dx, segments in ((0.0, 1), (0.05, 1), (0.0501, 2), (0.125, 3), (0.5, 10)):
        assert mv.segment_count(a, a + [dx, 0, 0, 0, 0, 0]) == segments
    direct = WorkspaceMotionValidator(ss.getSpaceInformation(), ss.checker, 1)
    assert direct.resolution == 1.0 and type(direct.resolution) is float
    with pytest.raises(PlanningError, match="workspace resolution"):
        WorkspaceMotionValidator(ss.getSpaceInformation(), ss.checker, 0.0)


def test_validator_answers_and_counts(lshape):
    from sv_planning.planning import Box, Pose, Scene

    wall = Scene((Box("wall", Pose((0.0, 0.0, 0.0)), size=(0.1, 3.0, 3.0)),), name="wall")
    ss = make_setup(lshape, wall, workspace_resolution=0.05)
    mv = ss.motion_validator
    left, right = np.array([-1.0, 0, 0, 0, 0, 0]), np.array([1.0, 0, 0, 0, 0, 0])
    inside = np.array([0.0, 0, 0, 0, 0, 0])
    assert mv.motion_valid(left, left + [0.3, 0, 0, 0, 0, 0])
    assert mv.motion_valid(left, left)
    assert not mv.motion_valid(left, inside)  # the end is in the wall
    assert not mv.motion_valid(left, right)  # the middle is
    assert (mv.checked, mv.invalid) == (4, 2)
    si = ss.getSpaceInformation()
    assert si.checkMotion(ss.state(right), ss.state(right + [0.2, 0, 0, 0, 0, 0]))
    assert not si.checkMotion(ss.state(right), ss.state(left))
    assert (mv.checked, mv.invalid) == (6, 3)
    # every state at the validator's spacing of a valid motion is free
    checker = CollisionChecker(lshape, wall)
    a, b = right, right + [0.4, 0.3, 0, 1.0, 0, 0]
    assert mv.motion_valid(a, b)
    assert checker.valid(lshape.interpolate(a, b, mv.segment_count(a, b))[0]).all()


def test_the_last_joints_weight_is_the_geometrys_reach_from_it(any_robot, rng):
    """The weight of a geometry's own joint is the farthest its bounding box's corners come
    from that joint's origin, which Pinocchio's placements show at any configuration."""
    import pinocchio as pin

    robot = any_robot
    bound = DisplacementBound(robot)
    q = robot.sample_uniform(1, rng)[0]
    data, gdata = robot.model.createData(), pin.GeometryData(robot.collision_model)
    pin.forwardKinematics(robot.model, data, robot.to_pinocchio(q))
    pin.updateGeometryPlacements(robot.model, data, robot.collision_model, gdata)
    objects = robot.collision_model.geometryObjects
    for row, g, corners in zip(bound.weights, bound.geometries, bound.corners):
        k = int(objects[int(g)].parentJoint)
        jt = robot.kinematics.joints[k - 1]
        if not jt.revolute:
            continue
        m = gdata.oMg[int(g)]
        world = corners @ m.rotation.T + m.translation
        reach = np.linalg.norm(world - data.oMi[k].translation, axis=1).max()
        assert row[jt.coordinate] == pytest.approx(reach, rel=1e-9)
