"""A free-flying rigid body: configuration ``(x, y, z, yaw, pitch, roll)``.

The configuration is the body frame's origin ``p = (x, y, z)`` and its orientation
``R = Rz(yaw) · Ry(pitch) · Rx(roll)``, so a point ``b`` of the body frame lies at
``p + R b``. It is a Pinocchio chain of three prismatic joints (x, y, z) followed by three
revolute joints (z, y, x), so that a straight line in these six coordinates is exactly the
motion the swept-volume labels describe. Positions are bounded per axis by a box, angles
by ±π. The L-shape (:mod:`.lshape`) and the mesh bodies (:mod:`.mesh`) are such bodies.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .robot import Robot

#: The L-shape's position bound: positions within ±1.5 m.
POSITION_BOUND = 1.5
JOINT_NAMES = ("x", "y", "z", "yaw", "pitch", "roll")


def rigid_body(
    name: str,
    shapes: list[tuple[str, object, pin.SE3]],
    position_bound: float = POSITION_BOUND,
    *,
    position_bounds=None,
) -> Robot:
    """A free-flying rigid body with configuration ``(x, y, z, yaw, pitch, roll)``.

    Args:
        name: the robot's name.
        shapes: ``(name, coal shape, placement in the body frame)`` for each collision shape.
        position_bound: positions are bounded by ``±position_bound`` on each axis (the
            L-shape's ±1.5 m), unless ``position_bounds`` is given.
        position_bounds: ``(lower, upper)``, each three numbers: position ``k`` lies in
            ``[lower[k], upper[k]]``. Angles are bounded by ±π either way.

    """
    if position_bounds is None:
        lower_p = np.full(3, -float(position_bound))
        upper_p = np.full(3, float(position_bound))
    else:
        lower_p, upper_p = (np.asarray(b, dtype=np.float64).reshape(3) for b in position_bounds)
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
    lower = np.concatenate([lower_p, [-np.pi] * 3])
    upper = np.concatenate([upper_p, [np.pi] * 3])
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
