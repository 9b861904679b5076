import itertools
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin

import sv_planning as sv
from sv_planning.robots import example_robot_data_share
from sv_planning.robots.lshape import BARS, centre_of_mass


def test_builtin_robots_have_expected_dof_and_bounds(any_robot):
    expected = {"lshape": 6, "iiwa14": 7, "panda": 7}
    assert any_robot.dof == expected[any_robot.name]
    assert any_robot.lower.shape == any_robot.upper.shape == (any_robot.dof,)
    assert np.all(any_robot.lower < any_robot.upper)


def test_lshape_bounds_and_geometry(lshape):
    np.testing.assert_allclose(lshape.upper, [1.5, 1.5, 1.5, np.pi, np.pi, np.pi])
    np.testing.assert_allclose(lshape.lower, -lshape.upper)
    np.testing.assert_allclose(centre_of_mass(), [0.7 / 6, 1.3 / 6, 0.0])
    # At q = 0 the bars sit where the description puts them, shifted to the centre of mass.
    place = lshape.geometry_placements(np.zeros((1, 6)))[0]
    for k, (lo, hi) in enumerate(BARS):
        np.testing.assert_allclose(place[k, :, :3], np.eye(3))
        np.testing.assert_allclose(place[k, :, 3], (lo + hi) / 2 - centre_of_mass(), atol=1e-15)


def test_lshape_orientation_is_rz_ry_rx(lshape):
    yaw, pitch, roll = 0.3, -0.7, 1.1
    place = lshape.geometry_placements(np.array([[0.1, 0.2, 0.3, yaw, pitch, roll]]))[0]
    rz = pin.utils.rotate("z", yaw)
    ry = pin.utils.rotate("y", pitch)
    rx = pin.utils.rotate("x", roll)
    np.testing.assert_allclose(place[0, :, :3], rz @ ry @ rx, atol=1e-12)
    offset = (BARS[0][0] + BARS[0][1]) / 2 - centre_of_mass()
    np.testing.assert_allclose(place[0, :, 3], [0.1, 0.2, 0.3] + rz @ ry @ rx @ offset, atol=1e-12)


def test_panda_fingers_locked_and_srdf_applied(panda):
    assert panda.joint_names == tuple(f"panda_joint{i}" for i in range(1, 8))
    np.testing.assert_allclose(panda.lower[3], -3.0718)
    np.testing.assert_allclose(panda.upper[5], 3.7525)
    names = panda.geometry_names()
    pairs = {
        frozenset((names[p.first], names[p.second])) for p in panda.collision_model.collisionPairs
    }
    # panda.srdf disables link0-link2 (not adjacent): pruning must have removed it.
    assert frozenset(("panda_link0_0", "panda_link2_0")) not in pairs
    assert frozenset(("panda_link0_0", "panda_link1_0")) not in pairs  # adjacent
    # exactly the pairs of geometries on different links that the SRDF does not disable
    srdf = (example_robot_data_share() / "example-robot-data" / "robots" / "panda_description"
            / "srdf" / "panda.srdf")  # fmt: skip
    disabled = {
        frozenset((e.get("link1"), e.get("link2")))
        for e in ET.parse(srdf).getroot().iter("disable_collisions")
    }
    link = {g.name: panda.model.frames[g.parentFrame].name
            for g in panda.collision_model.geometryObjects}  # fmt: skip
    expected = {
        frozenset((a, b))
        for a, b in itertools.combinations(names, 2)
        if link[a] != link[b] and frozenset((link[a], link[b])) not in disabled
    }
    assert pairs == expected and len(pairs) == 44


def test_iiwa14_kinematics_from_public_data(iiwa14):
    np.testing.assert_allclose(
        np.degrees(iiwa14.upper), [170, 120, 170, 120, 170, 120, 175], atol=1e-6
    )
    np.testing.assert_allclose(iiwa14.lower, -iiwa14.upper)
    model = iiwa14.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, np.zeros(model.nq))
    flange = [f.name for f in model.frames if "ee" in f.name or "flange" in f.name]
    assert flange, [f.name for f in model.frames]
    z = data.oMf[model.getFrameId(flange[0])].translation
    np.testing.assert_allclose(z, [0, 0, 1.306], atol=1e-6)


def test_batched_kinematics_match_pinocchio(any_robot, rng):
    robot = any_robot
    q = robot.sample_uniform(4, rng)
    ours = robot.geometry_placements(q)
    data = robot.model.createData()
    gdata = pin.GeometryData(robot.collision_model)
    for n in range(len(q)):
        pin.updateGeometryPlacements(
            robot.model, data, robot.collision_model, gdata, robot.to_pinocchio(q[n])
        )
        for g in range(robot.collision_model.ngeoms):
            np.testing.assert_allclose(ours[n, g, :, :3], gdata.oMg[g].rotation, atol=1e-12)
            np.testing.assert_allclose(ours[n, g, :, 3], gdata.oMg[g].translation, atol=1e-12)


def test_interpolation_is_equation_1(lshape, rng):
    a, b = lshape.sample_uniform(2, rng)
    path = lshape.interpolate(a, b, 10)[0]
    assert path.shape == (11, 6)
    np.testing.assert_array_equal(path[0], a)
    np.testing.assert_array_equal(path[-1], b)
    np.testing.assert_allclose(path[3], 0.7 * a + 0.3 * b)
    # the reverse motion visits bit-identical configurations
    np.testing.assert_array_equal(lshape.interpolate(b, a, 10)[0][::-1], path)


def test_continuous_joint_urdf(tmp_path, rng):
    urdf = tmp_path / "wheel.urdf"
    urdf.write_text(
        """<robot name="wheel">
  <link name="base"/>
  <link name="arm"><collision><origin xyz="0.2 0 0"/><geometry><box size="0.4 0.05 0.05"/></geometry></collision>
    <inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="spin" type="continuous"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/></joint>
</robot>"""
    )
    robot = sv.load_robot(urdf)
    assert robot.name == "wheel" and robot.dof == 1
    np.testing.assert_allclose([robot.lower[0], robot.upper[0]], [-np.pi, np.pi])
    place = robot.geometry_placements(np.array([[np.pi / 2]]))[0, 0]
    np.testing.assert_allclose(place[:, 3], [0, 0.2, 0], atol=1e-12)


def _pairs(robot):
    names = robot.geometry_names()
    return {
        frozenset((names[p.first], names[p.second])) for p in robot.collision_model.collisionPairs
    }


def test_user_urdf_with_locked_joint_by_name(panda, rng):
    share = sv.robots.example_robot_data_share()
    urdf = share / "example-robot-data/robots/panda_description/urdf/panda.urdf"
    srdf = share / "example-robot-data/robots/panda_description/srdf/panda.srdf"
    fingers = ["panda_finger_joint1", "panda_finger_joint2"]
    robot = sv.load_robot(urdf, package_dirs=[share], locked_joints=fingers)
    assert robot.dof == 7
    assert robot.name == "panda"
    # the built-in Panda is this URDF with the fingers locked open (0.04 m) and its SRDF
    assert robot.joint_names == panda.joint_names
    np.testing.assert_array_equal([robot.lower, robot.upper], [panda.lower, panda.upper])
    assert robot.geometry_names() == panda.geometry_names()
    q = panda.sample_uniform(5, rng)
    ours, theirs = robot.geometry_placements(q), panda.geometry_placements(q)
    finger = np.array(["finger" in n for n in panda.geometry_names()])
    np.testing.assert_allclose(ours[:, ~finger], theirs[:, ~finger], atol=1e-12)
    # a finger locked by name sits at the middle of its travel [0, 0.04]: 2 cm from open
    moved = np.linalg.norm(ours[:, finger, :, 3] - theirs[:, finger, :, 3], axis=-1)
    np.testing.assert_allclose(moved, 0.02, atol=1e-12)
    np.testing.assert_allclose(ours[:, finger, :, :3], theirs[:, finger, :, :3], atol=1e-12)
    # no SRDF given: no pair is pruned beyond the adjacent ones
    assert _pairs(robot) > _pairs(panda)
    same = sv.load_robot(urdf, srdf=srdf, package_dirs=[share],
                         locked_joints=dict.fromkeys(fingers, 0.04))  # fmt: skip
    np.testing.assert_allclose(same.geometry_placements(q), theirs, atol=1e-12)
    assert _pairs(same) == _pairs(panda)
