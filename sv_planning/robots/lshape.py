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

from .robot import Robot

#: The two bars as (min corner, max corner) in the uncentred body frame, metres.
BARS = (
    (np.array([0.0, 0.0, -0.05]), np.array([0.4, 0.1, 0.05])),
    (np.array([0.0, 0.1, -0.05]), np.array([0.1, 0.6, 0.05])),
)
POSITION_BOUND = 1.5
JOINT_NAMES = ("x", "y", "z", "yaw", "pitch", "roll")


def centre_of_mass() -> np.ndarray:
    """Centre of mass of the two bars (uniform density), in the uncentred body frame."""
    volumes = np.array([np.prod(hi - lo) for lo, hi in BARS])
    centres = np.array([(lo + hi) / 2 for lo, hi in BARS])
    return volumes @ centres / volumes.sum()


def rigid_body(
    name: str,
    shapes: list[tuple[str, object, pin.SE3]],
    position_bound: float = POSITION_BOUND,
) -> Robot:
    """A free-flying rigid body with configuration ``(x, y, z, yaw, pitch, roll)``.

    Args:
        name: the robot's name.
        shapes: ``(name, coal shape, placement in the body frame)`` for each collision shape.
        position_bound: positions are bounded by ``±position_bound`` metres, angles by ±π.

    """
    model = pin.Model()
    model.name = name
    joint_types = (
        pin.JointModelPX(),
        pin.JointModelPY(),
        pin.JointModelPZ(),
        pin.JointModelRZ(),
        pin.JointModelRY(),
        pin.JointModelRX(),
    )
    parent = 0
    for joint_name, joint in zip(JOINT_NAMES, joint_types):
        parent = model.addJoint(parent, joint, pin.SE3.Identity(), joint_name)
    model.appendBodyToJoint(parent, pin.Inertia.FromBox(1.0, 0.4, 0.6, 0.1), pin.SE3.Identity())
    frame = model.addBodyFrame("body", parent, pin.SE3.Identity(), 0)
    lower = np.array([-position_bound] * 3 + [-np.pi] * 3)
    upper = -lower
    model.lowerPositionLimit = lower.copy()
    model.upperPositionLimit = upper.copy()
    geometry = pin.GeometryModel()
    for shape_name, shape, placement in shapes:
        geometry.addGeometryObject(pin.GeometryObject(shape_name, parent, frame, placement, shape))
    return Robot(
        name=name,
        model=model,
        collision_model=geometry,
        joint_names=JOINT_NAMES,
        lower=lower,
        upper=upper,
        shift_invariant=(0, 1, 2),
    )


def build_lshape() -> Robot:
    """Build the L-shaped body with bounds ±1.5 m for positions and ±π for angles."""
    com = centre_of_mass()
    shapes = [
        (f"bar{k}", coal.Box(*(hi - lo)), pin.SE3(np.eye(3), (lo + hi) / 2 - com))
        for k, (lo, hi) in enumerate(BARS)
    ]
    return rigid_body("lshape", shapes)
