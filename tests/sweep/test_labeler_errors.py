import numpy as np
import pytest

import sv_planning as sv


@pytest.mark.parametrize("resolution", [0, -0.01, np.nan, np.inf, "fine"])
def test_bad_resolution(lshape, resolution):
    with pytest.raises(sv.LabelerSettingsError, match="resolution"):
        sv.SweptVolumeLabeler(lshape, resolution=resolution)


@pytest.mark.parametrize("steps", [0, -3, 2.5, True, "100"])
def test_bad_steps(lshape, steps):
    with pytest.raises(sv.LabelerSettingsError, match="steps"):
        sv.SweptVolumeLabeler(lshape, steps=steps)


def test_not_a_robot():
    with pytest.raises(sv.LabelerSettingsError, match="load_robot"):
        sv.SweptVolumeLabeler("lshape")


def test_bad_motions(lshape):
    lab = sv.SweptVolumeLabeler(lshape, resolution=0.05, steps=5)
    with pytest.raises(sv.ConfigurationError, match="q1"):
        lab.volume(np.zeros(3), np.zeros(6))
    with pytest.raises(sv.ConfigurationError, match="q2.*outside"):
        lab.volume(np.zeros(6), [0, 0, 0, 4, 0, 0])
    with pytest.raises(sv.ConfigurationError, match="not finite"):
        lab.volumes(np.zeros((2, 6)), np.full((2, 6), np.nan))
    with pytest.raises(sv.SVPlanningError, match="same number"):
        lab.volumes(np.zeros((2, 6)), np.zeros((3, 6)))
    with pytest.raises(sv.SVPlanningError, match="volumes"):
        lab.volume(np.zeros((2, 6)), np.zeros((2, 6)))


def test_unsupported_shape_is_named(tmp_path):
    import coal
    import pinocchio as pin

    from sv_planning.robots.lshape import rigid_body

    robot = rigid_body("cone", [("tip", coal.Cone(0.1, 0.2), pin.SE3.Identity())])
    with pytest.raises(sv.RobotDescriptionError, match="'tip' is a Cone"):
        sv.SweptVolumeLabeler(robot)
