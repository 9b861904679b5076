"""`Robot`: a kinematic model, its collision geometry and its configuration bounds."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from .._warn import warn
from ..errors import ConfigurationError
from .kinematics import ChainKinematics, compose
from .spec import RobotSpec

#: Configurations this far outside the bounds (rounding in user code) are still accepted.
BOUNDS_TOLERANCE = 1e-9

#: A planning problem's start or goal this far outside a joint's limits (radians, or metres
#: for a prismatic joint) is moved onto the limit with a :class:`BoundsWarning`; further out
#: it is refused. Published problem sets round their joint values, and a few of
#: MotionBenchMaker's Panda problems sit up to 0.03 rad outside example-robot-data's limits:
#: those are refused, not silently moved.
CLAMP_TOLERANCE = 1e-3


class BoundsWarning(UserWarning):
    """A start or goal slightly outside a joint's limits was moved onto the limit."""


@dataclass(eq=False)
class Robot:
    """A robot whose configuration is one real number per degree of freedom.

    Configurations are float64 arrays of shape ``(dof,)`` or ``(n, dof)``, in the order of
    :attr:`joint_names`. Continuous joints are given as angles (Pinocchio stores them as
    cosine and sine; :meth:`to_pinocchio` converts).

    Attributes:
        name: short name, e.g. ``"panda"``.
        model: the Pinocchio kinematic model (locked joints already removed).
        collision_model: the Pinocchio geometry model with Coal shapes, and the
            self-collision pairs that remain after the SRDF's pruning.
        joint_names: one name per degree of freedom.
        lower: lower bounds, shape (dof,).
        upper: upper bounds, shape (dof,).
        source: where the description came from (a path, or ``"built-in"``).
        shift_invariant: coordinates along which SV does not change (the L-shape's position).
        spec: the description :func:`load_robot` built it from, with the content hash of
            its files; None for a robot built by hand.

    """

    name: str
    model: pin.Model
    collision_model: pin.GeometryModel
    joint_names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    source: str = "built-in"
    shift_invariant: tuple[int, ...] = ()
    spec: RobotSpec | None = None
    _kinematics: ChainKinematics = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.lower = np.asarray(self.lower, dtype=np.float64).copy()
        self.upper = np.asarray(self.upper, dtype=np.float64).copy()
        self.lower.flags.writeable = False
        self.upper.flags.writeable = False
        self._kinematics = ChainKinematics(self.model)
        geoms = self.collision_model.geometryObjects
        self._geom_joint = np.array([g.parentJoint for g in geoms], dtype=np.intp)
        self._geom_rot = np.array([np.array(g.placement.rotation) for g in geoms]).reshape(-1, 3, 3)
        self._geom_pos = np.array([np.array(g.placement.translation) for g in geoms]).reshape(-1, 3)

    @property
    def dof(self) -> int:
        """Number of degrees of freedom."""
        return len(self.joint_names)

    @property
    def revolute_coordinates(self) -> tuple[int, ...]:
        """Indices of the coordinates that are joint angles (the rest are lengths)."""
        return tuple(sorted(j.coordinate for j in self._kinematics.joints if j.revolute))

    def __repr__(self) -> str:
        return f"Robot({self.name!r}, dof={self.dof}, geometries={self.collision_model.ngeoms})"

    def check_configurations(self, q, what: str = "q") -> np.ndarray:
        """Validate configurations and return them as a float64 array of shape (n, dof).

        Args:
            q: one configuration ``(dof,)`` or many ``(n, dof)``.
            what: the argument's name, for error messages.

        Raises:
            ConfigurationError: wrong shape, non-finite values, or values outside
                ``[lower, upper]``.

        """
        try:
            arr = np.asarray(q, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ConfigurationError(f"{what} must be numeric, got {q!r}") from exc
        if arr.ndim == 1:
            arr = arr[None, :]
        if arr.ndim != 2 or arr.shape[1] != self.dof:
            raise ConfigurationError(
                f"{what} must have shape ({self.dof},) or (n, {self.dof}) for {self.name}, "
                f"got {np.shape(q)}"
            )
        bad = ~np.isfinite(arr)
        if bad.any():
            row, col = np.argwhere(bad)[0]
            raise ConfigurationError(
                f"{what}[{row}, {col}] = {arr[row, col]} is not finite "
                f"({self.joint_names[col]} of {self.name})"
            )
        below = arr < self.lower - BOUNDS_TOLERANCE
        above = arr > self.upper + BOUNDS_TOLERANCE
        if below.any() or above.any():
            row, col = np.argwhere(below | above)[0]
            raise ConfigurationError(
                f"{what}[{row}, {col}] = {arr[row, col]:.6g} is outside the bounds of "
                f"{self.joint_names[col]}: [{self.lower[col]:.6g}, {self.upper[col]:.6g}]"
            )
        return arr

    def clamp_configuration(self, q, what: str = "q", tolerance: float = CLAMP_TOLERANCE):
        """``q`` (dof,) with values at most ``tolerance`` outside the bounds moved onto them.

        Each moved value gives a :class:`BoundsWarning` naming the joint; the call is for a
        planning problem's start and goal, whose files round their numbers.

        Raises:
            ConfigurationError: wrong shape, non-finite values, or a value further than
                ``tolerance`` outside ``[lower, upper]`` (the message of
                :meth:`check_configurations`).

        """
        try:
            arr = np.array(q, dtype=np.float64)  # a copy: the caller's array stays as it was
        except (TypeError, ValueError) as exc:
            raise ConfigurationError(f"{what} must be numeric, got {q!r}") from exc
        if arr.shape == (self.dof,) and np.isfinite(arr).all():
            clamped = np.clip(arr, self.lower, self.upper)
            moved = np.flatnonzero((clamped != arr) & (np.abs(clamped - arr) <= tolerance))
            for col in moved:
                warn(
                    f"{what}: {self.joint_names[col]} = {arr[col]:.6g} is outside its limits "
                    f"[{self.lower[col]:.6g}, {self.upper[col]:.6g}] by "
                    f"{abs(clamped[col] - arr[col]):.2g}; moved onto the limit",
                    BoundsWarning,
                )
            arr[moved] = clamped[moved]
        return self.check_configurations(arr, what)[0]  # shape, NaN, and what stays outside

    def interpolate(self, q1, q2, steps: int) -> np.ndarray:
        """The straight line of eq. (1): ``c_n = (1 - n/N) c1 + (n/N) c2`` for n = 0..N.

        Args:
            q1: start configurations, (dof,) or (m, dof).
            q2: end configurations, same shape as ``q1``.
            steps: N, the number of intervals.

        Returns:
            Array of shape (m, N + 1, dof); the endpoints are exactly ``q1`` and ``q2``.

        """
        a = self.check_configurations(q1, "q1")
        b = self.check_configurations(q2, "q2")
        if a.shape != b.shape:
            raise ConfigurationError(
                f"q1 and q2 must have the same shape, got {a.shape} and {b.shape}"
            )
        # Each half of the line is measured from its own end, and the midpoint is
        # 0.5 a + 0.5 b, so that (in floating point, bit for bit) the motion b -> a visits
        # the same configurations as a -> b in reverse order, the endpoints are exactly a
        # and b, and a motion from a to itself stays exactly at a.
        n = np.arange(steps + 1)
        s = (n / steps)[None, :, None]
        t = ((steps - n) / steps)[None, :, None]
        a3, b3 = a[:, None, :], b[:, None, :]
        path = np.where(2 * n[None, :, None] < steps, a3 + s * (b3 - a3), b3 + t * (a3 - b3))
        if steps % 2 == 0:
            path[:, steps // 2] = 0.5 * a + 0.5 * b
        return path

    def to_pinocchio(self, q) -> np.ndarray:
        """Convert configurations (dof,) or (n, dof) to Pinocchio's ``q`` vectors."""
        arr = np.atleast_2d(np.asarray(q, dtype=np.float64))
        out = np.zeros((arr.shape[0], self.model.nq))
        for j in range(1, self.model.njoints):
            joint = self.model.joints[j]
            value = arr[:, joint.idx_v]
            if joint.nq == 2:
                out[:, joint.idx_q] = np.cos(value)
                out[:, joint.idx_q + 1] = np.sin(value)
            else:
                out[:, joint.idx_q] = value
        return out[0] if np.ndim(q) == 1 else out

    def joint_placements(self, q) -> tuple[np.ndarray, np.ndarray]:
        """World placements of the joint frames, batched (see :class:`ChainKinematics`)."""
        return self._kinematics.joint_placements(np.atleast_2d(np.asarray(q, dtype=np.float64)))

    def geometry_placements(self, q, geometries=None) -> np.ndarray:
        """World placements of the collision geometries for many configurations at once.

        Args:
            q: configurations (n, dof); not validated here (callers validate once).
            geometries: indices of the geometries wanted (default: all, in order).

        Returns:
            Array (n, ngeoms, 3, 4): rotation in ``[..., :3]``, translation in ``[..., 3]``.

        """
        rot, pos = self.joint_placements(q)
        joint, mount_rot, mount_pos = self.geometry_mounts
        if geometries is not None:
            joint, mount_rot, mount_pos = (
                joint[geometries],
                mount_rot[geometries],
                mount_pos[geometries],
            )
        r, p = compose(rot[:, joint], pos[:, joint], mount_rot, mount_pos)
        out = np.empty(r.shape[:2] + (3, 4))
        out[..., :3] = r
        out[..., 3] = p
        return out

    @property
    def kinematics(self) -> ChainKinematics:
        """The batched forward kinematics behind :meth:`joint_placements`."""
        return self._kinematics

    @property
    def geometry_mounts(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Where each collision geometry sits: its joint (G,), rotation (G, 3, 3), offset (G, 3)."""
        return self._geom_joint, self._geom_rot, self._geom_pos

    def sample_uniform(self, n: int, rng: np.random.Generator | int | None = None) -> np.ndarray:
        """``n`` configurations drawn uniformly within the bounds, shape (n, dof)."""
        rng = np.random.default_rng(rng)
        return rng.uniform(self.lower, self.upper, size=(n, self.dof))

    def geometry_names(self) -> Sequence[str]:
        """Names of the collision geometries, in :meth:`geometry_placements` order."""
        return [g.name for g in self.collision_model.geometryObjects]
