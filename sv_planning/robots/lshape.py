"""The paper's 6-DOF L-shaped rigid body.

Two 10 cm-thick bars, 40 cm wide and 60 cm high overall, 10 cm deep. In the body frame
before centring, the bars are ``[0, 0.4] × [0, 0.1] × [-0.05, 0.05]`` and
``[0, 0.1] × [0.1, 0.6] × [-0.05, 0.05]`` m; the frame's origin is then moved to the
centre of mass (axes unchanged).

The configuration is ``(x, y, z, yaw, pitch, roll)``: the centre of mass and the
orientation ``R = Rz(yaw) · Ry(pitch) · Rx(roll)``. It is modelled as a Pinocchio chain of
three prismatic joints (x, y, z) followed by three revolute joints (z, y, x), so that a
straight line in these six coordinates is exactly the motion the labels describe.
"""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin

from .rigid_body import JOINT_NAMES, POSITION_BOUND, rigid_body
from .robot import Robot

__all__ = ["BARS", "JOINT_NAMES", "POSITION_BOUND", "build_lshape", "centre_of_mass", "rigid_body"]

#: The two bars as (min corner, max corner) in the uncentred body frame, metres.
BARS = (
    (np.array([0.0, 0.0, -0.05]), np.array([0.4, 0.1, 0.05])),
    (np.array([0.0, 0.1, -0.05]), np.array([0.1, 0.6, 0.05])),
)


def centre_of_mass() -> np.ndarray:
    """Centre of mass of the two bars (uniform density), in the uncentred body frame."""
    volumes = np.array([np.prod(hi - lo) for lo, hi in BARS])
    centres = np.array([(lo + hi) / 2 for lo, hi in BARS])
    return volumes @ centres / volumes.sum()


def build_lshape() -> Robot:
    """Build the L-shaped body with bounds ±1.5 m for positions and ±π for angles."""
    com = centre_of_mass()
    shapes = [
        (f"bar{k}", coal.Box(*(hi - lo)), pin.SE3(np.eye(3), (lo + hi) / 2 - com))
        for k, (lo, hi) in enumerate(BARS)
    ]
    return rigid_body("lshape", shapes)
