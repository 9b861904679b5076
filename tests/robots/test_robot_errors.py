import numpy as np
import pytest

import sv_planning as sv


def test_unknown_robot_lists_choices():
    with pytest.raises(sv.UnknownRobotError, match="iiwa14, lshape, panda"):
        sv.load_robot("kuka")


def test_missing_urdf(tmp_path):
    with pytest.raises(sv.RobotDescriptionError, match="not found"):
        sv.load_robot(tmp_path / "nothing.urdf")


def test_malformed_urdf(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'>")
    with pytest.raises(sv.RobotDescriptionError, match="cannot parse URDF"):
        sv.load_robot(bad)


def test_missing_and_malformed_srdf(tmp_path):
    urdf = sv.robots.registry._DATA / "iiwa14.urdf"
    with pytest.raises(sv.RobotDescriptionError, match="SRDF file not found"):
        sv.load_robot(urdf, srdf=tmp_path / "none.srdf")
    bad = tmp_path / "bad.srdf"
    bad.write_text("<robot name='iiwa14'><disable_collisions link1=")
    with pytest.raises(sv.RobotDescriptionError, match="cannot parse SRDF"):
        sv.load_robot(urdf, srdf=bad)


def test_lock_unknown_joint(tmp_path):
    urdf = sv.robots.registry._DATA / "iiwa14.urdf"
    with pytest.raises(sv.RobotDescriptionError, match="no such joint"):
        sv.load_robot(urdf, locked_joints={"elbow": 0.0})


def test_builtin_rejects_urdf_options():
    with pytest.raises(sv.RobotDescriptionError, match="built-in"):
        sv.load_robot("panda", srdf="x.srdf")


@pytest.mark.parametrize(
    "q, match",
    [
        (np.zeros(5), r"shape \(6,\) or \(n, 6\)"),
        (np.zeros((2, 7)), r"shape \(6,\) or \(n, 6\)"),
        (np.zeros((1, 2, 6)), "shape"),
        ([0, 0, np.nan, 0, 0, 0], "not finite"),
        ([0, 0, 0, np.inf, 0, 0], "not finite"),
        ([1.6, 0, 0, 0, 0, 0], r"outside the bounds of x: \[-1.5, 1.5\]"),
        ([0, 0, 0, 0, -3.2, 0], "outside the bounds of pitch"),
        ("abc", "numeric"),
    ],
)
def test_bad_configurations(lshape, q, match):
    with pytest.raises(sv.ConfigurationError, match=match):
        lshape.check_configurations(q)
