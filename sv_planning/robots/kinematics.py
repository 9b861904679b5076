"""Forward kinematics of a Pinocchio model for many configurations at once.

Pinocchio evaluates one configuration per call; labeling a motion needs N + 1 of them
for every pair, so the chain is replayed here with numpy over a whole batch:

    oMi = oM_parent(i) · M_i · exp(q_i S_i)

where ``M_i`` is the joint's placement in its parent and ``S_i`` its motion axis (a
rotation for revolute joints, a translation for prismatic ones). Tests check the result
against ``pinocchio.forwardKinematics`` joint by joint.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..errors import RobotDescriptionError


@dataclass(frozen=True)
class _Joint:
    parent: int
    rotation: np.ndarray  # (3, 3) placement in the parent joint's frame
    translation: np.ndarray  # (3,)
    revolute: bool
    axis: np.ndarray  # (3,) unit axis in the joint's own frame
    coordinate: int  # index into the robot's configuration vector


def _joint_axis(joint: pin.JointModel) -> tuple[bool, np.ndarray]:
    data = joint.createData()
    joint.calc(data, _neutral(joint))
    motion = np.asarray(data.S).reshape(6)
    linear, angular = motion[:3], motion[3:]
    if np.linalg.norm(angular) > 1e-12:
        return True, angular / np.linalg.norm(angular)
    return False, linear / np.linalg.norm(linear)


def _neutral(joint: pin.JointModel) -> np.ndarray:
    q = np.zeros(joint.nq)
    if joint.nq == 2:  # unbounded revolute: (cos, sin)
        q[0] = 1.0
    return q


def _rotations(axes: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Rodrigues' formula for one axis and many angles: (n,) -> (n, 3, 3)."""
    x, y, z = axes
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    s = np.sin(angles)[:, None, None]
    c = np.cos(angles)[:, None, None]
    return np.eye(3) + s * k + (1.0 - c) * (k @ k)


class ChainKinematics:
    """Batched forward kinematics for models whose joints each have one degree of freedom.

    Args:
        model: a Pinocchio model with revolute (bounded or continuous) and prismatic
            joints only; lock any other joint before building the robot.

    Raises:
        RobotDescriptionError: a joint with more than one degree of freedom.

    """

    def __init__(self, model: pin.Model):
        self.joints: list[_Joint] = []
        for j in range(1, model.njoints):
            joint = model.joints[j]
            if joint.nv != 1:
                raise RobotDescriptionError(
                    f"joint {model.names[j]!r} is a {joint.shortname()} with {joint.nv} degrees of "
                    "freedom; only revolute and prismatic joints are supported "
                    "(lock it with locked_joints=...)"
                )
            revolute, axis = _joint_axis(joint)
            placement = model.jointPlacements[j]
            self.joints.append(
                _Joint(
                    parent=int(model.parents[j]),
                    rotation=np.array(placement.rotation),
                    translation=np.array(placement.translation),
                    revolute=revolute,
                    axis=axis,
                    coordinate=int(joint.idx_v),
                )
            )

    def joint_placements(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World placements of every joint frame.

        Args:
            q: configurations, shape (n, dof).

        Returns:
            (R, p): rotations (n, njoints, 3, 3) and translations (n, njoints, 3); index 0
            is the world frame.

        """
        n = q.shape[0]
        rot = np.empty((n, len(self.joints) + 1, 3, 3))
        pos = np.empty((n, len(self.joints) + 1, 3))
        rot[:, 0] = np.eye(3)
        pos[:, 0] = 0.0
        for i, joint in enumerate(self.joints, start=1):
            parent_r, parent_p = rot[:, joint.parent], pos[:, joint.parent]
            r = parent_r @ joint.rotation
            p = parent_p + parent_r @ joint.translation
            value = q[:, joint.coordinate]
            if joint.revolute:
                r = r @ _rotations(joint.axis, value)
            else:
                p = p + (r @ joint.axis) * value[:, None]
            rot[:, i], pos[:, i] = r, p
        return rot, pos
