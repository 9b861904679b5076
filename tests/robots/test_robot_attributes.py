"""Robot attributes and loaders that no other test reaches: each checked by what it does."""

import numpy as np
import pinocchio as pin
import pytest

import sv_planning as sv
from sv_planning.robots import load_urdf


def test_available_robots_are_the_loadable_names():
    names = sv.available_robots()
    assert list(names) == sorted(names)
    assert {"lshape", "iiwa14", "panda"} <= set(names)
    for name in names:
        assert sv.load_robot(name).name == name
    with pytest.raises(sv.UnknownRobotError) as err:
        sv.load_robot("kuka")
    assert all(name in str(err.value) for name in names)  # the message lists them


def test_load_urdf_is_what_load_robot_does_for_a_path(tmp_path):
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(
        """<robot name="arm">
  <link name="base"/>
  <link name="a"><collision><origin xyz="0.1 0 0"/><geometry><box size="0.2 0.05 0.05"/></geometry></collision>
    <inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="b"><collision><geometry><sphere radius="0.03"/></geometry></collision>
    <inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="turn" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="2" effort="1" velocity="1"/></joint>
  <joint name="slide" type="prismatic"><parent link="a"/><child link="b"/><origin xyz="0.2 0 0"/>
    <axis xyz="1 0 0"/><limit lower="0" upper="0.3" effort="1" velocity="1"/></joint>
</robot>"""
    )
    direct, via = load_urdf(urdf, name="two"), sv.load_robot(urdf, name="two")
    assert direct.name == via.name == "two" and direct.joint_names == ("turn", "slide")
    np.testing.assert_array_equal(direct.lower, [-1.0, 0.0])
    np.testing.assert_array_equal(direct.upper, [2.0, 0.3])
    q = np.array([[0.5, 0.1], [-1.0, 0.3]])
    np.testing.assert_array_equal(direct.geometry_placements(q), via.geometry_placements(q))
    # one angle and one length
    assert direct.revolute_coordinates == (0,)
    # the sphere at the slide's end: at angle θ and extension s, (0.2 + s)(cos θ, sin θ)
    place = direct.geometry_placements(q)[:, 1, :, 3]
    expected = (0.2 + q[:, 1:]) * np.column_stack([np.cos(q[:, 0]), np.sin(q[:, 0])])
    np.testing.assert_allclose(place[:, :2], expected, atol=1e-12)
    assert direct.shift_invariant == ()


def test_revolute_coordinates_name_the_angles(any_robot):
    robot = any_robot
    kinds = [robot.model.joints[j].shortname() for j in range(1, robot.model.njoints)]
    angles = tuple(i for i, k in enumerate(kinds) if k.startswith("JointModelR"))
    assert robot.revolute_coordinates == angles
    expected = {"lshape": (3, 4, 5), "iiwa14": tuple(range(7)), "panda": tuple(range(7))}
    assert robot.revolute_coordinates == expected[robot.name]


def test_joint_placements_are_pinocchios(any_robot, rng):
    robot = any_robot
    q = robot.sample_uniform(3, rng)
    rot, pos = robot.joint_placements(q)
    assert rot.shape == (3, robot.model.njoints, 3, 3) and pos.shape == (3, robot.model.njoints, 3)
    data = robot.model.createData()
    for n in range(3):
        pin.forwardKinematics(robot.model, data, robot.to_pinocchio(q[n]))
        for j in range(robot.model.njoints):  # 0 is the world frame
            np.testing.assert_allclose(rot[n, j], data.oMi[j].rotation, atol=1e-12)
            np.testing.assert_allclose(pos[n, j], data.oMi[j].translation, atol=1e-12)
    one_rot, one_pos = robot.joint_placements(q[0])  # one configuration as (dof,)
    np.testing.assert_array_equal(one_rot[0], rot[0])


def test_geometry_mounts_are_the_collision_models(any_robot, rng):
    robot = any_robot
    joint, rot, offset = robot.geometry_mounts
    objects = robot.collision_model.geometryObjects
    assert len(joint) == len(rot) == len(offset) == len(objects)
    for g, obj in enumerate(objects):
        assert joint[g] == obj.parentJoint
        np.testing.assert_array_equal(rot[g], obj.placement.rotation)
        np.testing.assert_array_equal(offset[g], obj.placement.translation)
    # a geometry's world placement is its joint's placement times its mount
    q = robot.sample_uniform(2, rng)
    jr, jp = robot.joint_placements(q)
    place = robot.geometry_placements(q)
    for g in range(len(objects)):
        np.testing.assert_allclose(place[:, g, :, :3], jr[:, joint[g]] @ rot[g], atol=1e-12)
        np.testing.assert_allclose(
            place[:, g, :, 3], jp[:, joint[g]] + jr[:, joint[g]] @ offset[g], atol=1e-12
        )


def test_shift_invariant_coordinates_move_the_body_rigidly(any_robot, rng):
    """Along a shift-invariant coordinate every geometry moves by the same translation, so a
    motion's swept volume does not change when both ends shift alike (by whole cubes here)."""
    robot = any_robot
    expected = {"lshape": (0, 1, 2), "iiwa14": (), "panda": ()}
    assert robot.shift_invariant == expected[robot.name]
    if not robot.shift_invariant:
        return
    q1, q2 = np.clip(robot.sample_uniform(2, rng) * 0.5, robot.lower, robot.upper)
    shift = np.zeros(robot.dof)
    shift[list(robot.shift_invariant)] = [0.25, -0.5, 0.15]  # whole cubes of 0.05 m
    moved = robot.geometry_placements(np.array([q1, q1 + shift]))
    np.testing.assert_allclose(moved[1, :, :, :3], moved[0, :, :, :3], atol=1e-12)
    step = moved[1, :, :, 3] - moved[0, :, :, 3]
    np.testing.assert_allclose(step, np.broadcast_to(shift[:3], step.shape), atol=1e-12)
    labeler = sv.SweptVolumeLabeler(robot, resolution=0.05, steps=10)
    assert labeler.volume(q1 + shift, q2 + shift) == pytest.approx(labeler.volume(q1, q2))
    # a shift of an angle is no such thing
    turn = np.zeros(robot.dof)
    turn[robot.revolute_coordinates[0]] = 0.7
    turned = robot.geometry_placements(np.array([q1, q1 + turn]))
    assert not np.allclose(turned[1, :, :, :3], turned[0, :, :, :3])
