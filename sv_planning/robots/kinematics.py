"""Forward kinematics of a Pinocchio model for many configurations at once.

Pinocchio evaluates one configuration per call; labeling a motion needs N + 1 of them
for every pair, so the chain is replayed here with numpy over a whole batch:

    oMi = oM_parent(i) · M_i · exp(q_i S_i)

where ``M_i`` is the joint's placement in its parent and ``S_i`` its motion axis (a
rotation for revolute joints, a translation for prismatic ones). Tests check the result
against ``pinocchio.forwardKinematics`` joint by joint.

Every product of matrices here is written out as elementwise products and sums in a fixed
order (:func:`matmul3`, :func:`matvec3`) rather than ``@`` or ``einsum``: numpy hands those
to BLAS or to SIMD loops that use fused multiply-adds in a machine-dependent order. Written
out, the placements are the same bits on every machine, and the same code run on torch
tensors (the labeler's torch backend) gives the same bits as on numpy arrays: only ``*``,
``+``, ``-``, slicing and broadcasting are used, each one IEEE operation per element. The
sines and cosines of the joint angles are taken once, by numpy (:meth:`ChainKinematics.trig`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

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
    cross: np.ndarray  # (3, 3) the axis's cross-product matrix K (revolute joints)
    cross2: np.ndarray  # (3, 3) K², written out as in matmul3
    angle: int  # column of this joint in the trig arrays, -1 for a prismatic joint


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


def matmul3(a, b):
    """``a @ b`` for (stacks of) 3 × 3 matrices: ``c_ij = (a_i0 b_0j + a_i1 b_1j) + a_i2 b_2j``.

    Works on numpy arrays and torch tensors alike, with broadcasting over leading axes.
    """
    return (a[..., :, 0:1] * b[..., 0:1, :] + a[..., :, 1:2] * b[..., 1:2, :]) + a[..., :, 2:3] * b[
        ..., 2:3, :
    ]


def matvec3(a, v):
    """``a @ v`` for (stacks of) 3 × 3 matrices and 3-vectors, in the order of :func:`matmul3`."""
    return (a[..., 0] * v[..., None, 0] + a[..., 1] * v[..., None, 1]) + a[..., 2] * v[..., None, 2]


def rodrigues(k, kk, eye, sines, cosines):
    """Rotations about one axis by many angles: ``I + sin θ K + (1 - cos θ) K²``, (n, 3, 3).

    ``k`` is the axis's cross-product matrix K and ``kk`` its square (constants).
    """
    return eye + sines[:, None, None] * k + (1.0 - cosines)[:, None, None] * kk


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
            x, y, z = axis
            cross = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
            self.joints.append(
                _Joint(
                    parent=int(model.parents[j]),
                    rotation=np.array(placement.rotation),
                    translation=np.array(placement.translation),
                    revolute=revolute,
                    axis=axis,
                    coordinate=int(joint.idx_v),
                    cross=cross,
                    cross2=matmul3(cross, cross),
                    angle=-1,
                )
            )
        angles = [i for i, jt in enumerate(self.joints) if jt.revolute]
        for col, i in enumerate(angles):
            self.joints[i] = replace(self.joints[i], angle=col)
        #: configuration coordinates of the revolute joints, in trig-column order
        self.angle_coordinates = np.array(
            [self.joints[i].coordinate for i in angles], dtype=np.intp
        )

    def trig(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Sines and cosines of the joint angles of configurations (n, dof): two (n, revolute).

        Always numpy's: the torch backend takes these too, so both share one libm.
        """
        angles = np.ascontiguousarray(q[:, self.angle_coordinates])
        return np.sin(angles), np.cos(angles)

    def converted(self, convert) -> list[_Joint]:
        """The joints with every array passed through ``convert`` (e.g. to a torch tensor)."""
        arrays = ("rotation", "translation", "axis", "cross", "cross2")
        return [replace(j, **{a: convert(getattr(j, a)) for a in arrays}) for j in self.joints]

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
        sines, cosines = self.trig(q)
        chain_placements(self.joints, q, sines, cosines, np.eye(3), rot, pos)
        return rot, pos


def chain_placements(joints, q, sines, cosines, eye, rot, pos) -> None:
    """Fill ``rot`` (n, J + 1, 3, 3) and ``pos`` (n, J + 1, 3) with the joints' world placements.

    Library-agnostic: ``joints`` (from :meth:`ChainKinematics.converted`), ``q``, the trig
    arrays, ``eye`` and the outputs are all numpy arrays or all torch tensors.
    """
    rot[:, 0] = eye
    pos[:, 0] = 0.0
    for i, joint in enumerate(joints, start=1):
        if joint.parent == 0:  # the world frame is the identity: no products to form
            r, p = joint.rotation, joint.translation
        else:
            parent_r, parent_p = rot[:, joint.parent], pos[:, joint.parent]
            r = matmul3(parent_r, joint.rotation)
            p = parent_p + matvec3(parent_r, joint.translation)
        if joint.revolute:
            a = joint.angle
            r = matmul3(r, rodrigues(joint.cross, joint.cross2, eye, sines[:, a], cosines[:, a]))
        else:
            p = p + matvec3(r, joint.axis) * q[:, joint.coordinate, None]
        rot[:, i], pos[:, i] = r, p


def compose(r1, p1, r2, p2):
    """The placement ``(r1, p1) · (r2, p2)``: ``(r1 r2, p1 + r1 p2)``, for numpy or torch."""
    return matmul3(r1, r2), p1 + matvec3(r1, p2)
