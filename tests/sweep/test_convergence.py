import coal
import numpy as np
import pinocchio as pin

import sv_planning as sv
from sv_planning.robots.lshape import rigid_body


def test_translating_sphere_converges_to_capsule_volume():
    r, length = 0.1, 0.3
    ball = rigid_body("ball", [("ball", coal.Sphere(r), pin.SE3.Identity())])
    exact = 4 / 3 * np.pi * r**3 + np.pi * r**2 * length
    q1 = np.array([0.0123, 0.0456, 0.0789, 0, 0, 0])
    q2 = q1 + [length, 0, 0, 0, 0, 0]
    errors = []
    for delta in (0.04, 0.02, 0.01, 0.005):
        v = sv.SweptVolumeLabeler(ball, resolution=delta, steps=100).volume(q1, q2)
        assert v >= exact  # conservative occupancy never undercounts
        errors.append((v - exact) / exact)
    # first-order convergence: halving Δ at least nearly halves the error
    for coarse, fine in zip(errors, errors[1:]):
        assert fine < 0.6 * coarse, errors
    assert errors[-1] < 0.1, errors


def test_pose_volume_converges_to_lshape_volume(lshape):
    q = np.array([0.01, 0.02, 0.03, 0.4, 0.3, 0.2])
    errors = []
    for delta in (0.02, 0.01, 0.005):
        v = sv.SweptVolumeLabeler(lshape, resolution=delta).pose_volume(q)
        errors.append(v / 0.009 - 1)
    assert errors[0] > errors[1] > errors[2] > 0
