"""`SE3Distance`: OMPL's own distance between two poses of a free-flying body.

The baseline an OMPL user knows for a rigid body. ``ob.SE3StateSpace`` is the compound of
``RealVectorStateSpace(3)`` and ``SO3StateSpace``, each of weight 1, and its distance is
the weighted sum of theirs::

    d(a, b) = ‖p_a − p_b‖ + acos(|⟨h_a, h_b⟩|)

where ``h`` is the orientation's unit quaternion; ``acos(|⟨h_a, h_b⟩|)`` is half the angle
of the rotation from one orientation to the other, as ``SO3StateSpace::distance`` computes
it (and 0 where ``|⟨h_a, h_b⟩| > 1 − 10⁻⁹``, its tolerance for a unit quaternion's norm).

The body's configuration is ``(x, y, z, yaw, pitch, roll)`` with ``R = Rz(yaw) Ry(pitch)
Rx(roll)`` (:mod:`sv_planning.robots.lshape`); planning stays in the six coordinates (the
straight line the labels describe), only the metric reads them as a pose.
"""

from __future__ import annotations

import numpy as np

from ..errors import MetricError
from ..robots import Robot
from .metric import Metric

#: ``SO3StateSpace``'s tolerance: a quaternion product this close to 1 is distance 0.
MAX_QUATERNION_NORM_ERROR = 1e-9


def quaternions(Q: np.ndarray) -> np.ndarray:
    """Unit quaternions ``(x, y, z, w)`` (n, 4) of ``R = Rz(yaw) Ry(pitch) Rx(roll)``.

    ``Q`` is (n, 6) ``(x, y, z, yaw, pitch, roll)`` or (n, 3) ``(yaw, pitch, roll)``.
    """
    angles = np.asarray(Q, dtype=np.float64)[:, -3:] / 2.0
    cy, cp, cr = np.cos(angles).T
    sy, sp, sr = np.sin(angles).T
    return np.stack(
        [
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy,
        ],
        axis=1,
    )


class SE3Distance(Metric):
    """OMPL's ``SE3StateSpace`` distance on a free body's six coordinates.

    Args:
        robot: a free-flying body (the L-shape, or a body from a mesh): configurations
            ``(x, y, z, yaw, pitch, roll)``.

    Raises:
        MetricError: ``robot`` is not a free-flying body of six coordinates.
    """

    name = "se3"

    def __init__(self, robot: Robot):
        if not isinstance(robot, Robot):
            raise MetricError(f"SE3Distance needs a Robot, got {type(robot).__name__}")
        if robot.dof != 6 or tuple(robot.shift_invariant) != (0, 1, 2):
            raise MetricError(
                f"SE3Distance is for a free-flying body (x, y, z, yaw, pitch, roll); "
                f"{robot.name!r} has {robot.dof} joints {list(robot.joint_names)}"
            )
        super().__init__(6)

    def _distances(self, q, Q):
        return self._pairwise(np.broadcast_to(q, Q.shape), Q)

    def _pairwise(self, A, B):
        translation = np.linalg.norm(A[:, :3] - B[:, :3], axis=1)
        dot = np.abs(np.einsum("ij,ij->i", quaternions(A), quaternions(B)))
        rotation = np.where(
            dot > 1.0 - MAX_QUATERNION_NORM_ERROR, 0.0, np.arccos(np.minimum(dot, 1.0))
        )
        return translation + rotation
