"""Motion checking spaced by how far the robot moves in the workspace, not in C-space.

OMPL's discrete motion validator checks a motion at states a fixed C-space distance apart
(``resolution`` × the space's maximum extent). One radian of the first joint of an arm
moves its hand by a metre; one radian of the last joint moves it by centimetres; both get
the same number of checks. So the validator spends most of its checks where the robot
hardly moves, and SV′, which prefers motions that sweep little space, gains nothing from
them: its edges are cheap to check only if checks are spaced by how far the robot moves.

:class:`DisplacementBound` bounds how far any point of the robot's collision geometry moves
along the straight line from ``q1`` to ``q2``. For a chain of revolute and prismatic joints,
a point ``p`` moves at speed at most ``Σ_i |q̇_i| w_i(p)``, where ``w_i`` is 1 for a prismatic
joint and, for a revolute one, the distance from ``p`` to the joint's axis, itself at most
the distance from the joint's origin. Bounding that distance over all configurations (the
lengths of the links between the joint and the geometry, the travel of prismatic joints
between them, and the geometry's bounding box) gives, for each geometry ``g``, a row of
constant weights ``W[g]`` with

    max displacement along q1 -> q2  <=  max_g  W[g] · |q2 - q1|.

The bound holds for every configuration, so it is also a bound on every sub-segment: with
``n = ceil(bound / δ)`` equally spaced checks, no point of the robot moves more than ``δ``
metres between two checked states. This is the spacing of the adaptive checkers of
Schwarzer, Saha and Latombe (2005) without their distance queries.

:class:`WorkspaceMotionValidator` is an ``ob.MotionValidator`` that checks motions so;
``make_setup(..., workspace_resolution=δ)`` installs it. :class:`CSpaceMotionValidator` is
OMPL's ``DiscreteMotionValidator`` (the same states, in the same order), which
``make_setup`` installs otherwise. Both hand a motion's states to the collision checker in
one call (:meth:`CollisionChecker.first_collision`: batched kinematics and broad phase, the
narrow phase stopping at the first collision), instead of one Python call per state.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from ompl import base as ob

from ..errors import PlanningError
from ..robots import Robot
from .collision import CollisionChecker
from .states import StateConverter


def _corners(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The 8 corners of the box [lo, hi], (8, 3)."""
    idx = np.array([[(k >> b) & 1 for b in range(3)] for k in range(8)], dtype=bool)
    return np.where(idx, hi, lo)


class DisplacementBound:
    """An upper bound on how far any point of a robot moves along a straight C-space line.

    Args:
        robot: the robot; its joints must be revolute or prismatic (every :class:`Robot` is).

    Attributes:
        weights: (G, dof) array, one row per moving collision geometry: metres moved per
            unit of each coordinate (radians or metres), an upper bound over all
            configurations. Geometries fixed to the world are left out.
        names: the geometry of each row.
        geometries: its index in the robot's collision model.
        corners: (G, 8, 3) the corners of each geometry's bounding box, in its own frame.
    """

    def __init__(self, robot: Robot):
        model = robot.model
        joints = robot.kinematics.joints  # joints[j - 1] is Pinocchio joint j
        reach = np.maximum(np.abs(robot.lower), np.abs(robot.upper))
        # length[j]: the most the origin of joint j can be from the origin of its parent
        length = np.zeros(model.njoints)
        for j in range(1, model.njoints):
            jt = joints[j - 1]
            length[j] = np.linalg.norm(jt.translation)
            if not jt.revolute:
                length[j] += reach[jt.coordinate]
        rows, names, geometries, corners = [], [], [], []
        for index, g in enumerate(robot.collision_model.geometryObjects):
            k = int(g.parentJoint)
            if k == 0:
                continue
            shape = g.geometry
            shape.computeLocalAABB()
            box = _corners(np.asarray(shape.aabb_local.min_), np.asarray(shape.aabb_local.max_))
            geometries.append(index)
            corners.append(box)
            mount = g.placement
            points = box @ np.asarray(mount.rotation).T + np.asarray(mount.translation)
            # a box's farthest point from any point is one of its corners
            radius = float(np.max(np.linalg.norm(points, axis=1)))
            row = np.zeros(robot.dof)
            chain = 0.0  # the most joint k's origin can be from joint i's origin
            i = k
            while i != 0:
                jt = joints[i - 1]
                row[jt.coordinate] = chain + radius if jt.revolute else 1.0
                chain += length[i]
                i = int(model.parents[i])
            rows.append(row)
            names.append(g.name)
        if not rows:
            raise PlanningError(f"{robot.name} has no moving collision geometry")
        self.robot = robot
        self.weights = np.array(rows)
        self.weights.flags.writeable = False
        self.names = tuple(names)
        self.geometries = np.array(geometries, dtype=np.intp)
        self.corners = np.array(corners)
        self.corners.flags.writeable = False

    def corner_positions(self, q) -> np.ndarray:
        """World positions (n, G, 8, 3) of the bounding-box corners at configurations (n, dof).

        A point of a rigid box moves by an affine function of its position in the box, so
        the corners move at least as far as any other point of it: the bound is checked
        against these.
        """
        placements = self.robot.geometry_placements(np.atleast_2d(q), self.geometries)
        rot, pos = placements[..., :3], placements[..., 3]
        return np.einsum("ngij,gkj->ngki", rot, self.corners) + pos[:, :, None, :]

    def __call__(self, q1, q2) -> np.ndarray | float:
        """The bound in metres for motions ``q1 -> q2``: a float for (dof,), else (n,)."""
        d = np.abs(np.asarray(q2, dtype=np.float64) - np.asarray(q1, dtype=np.float64))
        out = np.max(np.atleast_2d(d) @ self.weights.T, axis=1)
        return float(out[0]) if d.ndim == 1 else out


@lru_cache(maxsize=4096)
def _check_order(n: int) -> np.ndarray:
    """Interpolation fractions k/n of the intermediate states 1..n-1, midpoints first.

    The order of OMPL's ``DiscreteMotionValidator``: the middle of the motion, then the
    middles of the two halves, and so on (a collision is usually found sooner).
    """
    order, queue = [], [(1, n - 1)]
    while queue:
        lo, hi = queue.pop(0)
        if lo > hi:
            continue
        mid = (lo + hi) // 2
        order.append(mid)
        queue.append((lo, mid - 1))
        queue.append((mid + 1, hi))
    out = np.array(order, dtype=np.float64) / n
    out.flags.writeable = False
    return out


def motion_states(q1: np.ndarray, q2: np.ndarray, segments: int) -> np.ndarray:
    """The states a discrete validator checks on ``q1 -> q2`` in ``segments``, in its order.

    The end ``q2`` first, then the intermediate states ``q1 + (k / segments) (q2 - q1)``
    midpoints first (:func:`_check_order`); ``q1`` is assumed valid. The arithmetic is
    OMPL's ``RealVectorStateSpace::interpolate``, so the states are the same bits.
    """
    t = _check_order(int(segments))
    out = np.empty((len(t) + 1, len(q1)))
    out[0] = q2
    out[1:] = q1 + (q2 - q1) * t[:, None]
    return out


def check_workspace_resolution(resolution) -> float:
    """δ of :class:`WorkspaceMotionValidator` as a float, or a :class:`PlanningError`."""
    if not (isinstance(resolution, (int, float)) and np.isfinite(resolution) and resolution > 0):
        raise PlanningError(
            f"workspace resolution must be a positive number of metres, got {resolution!r}"
        )
    return float(resolution)


class WorkspaceMotionValidator(ob.MotionValidator):
    """Checks a motion at states between which no point of the robot moves more than δ.

    As OMPL's discrete validator, it assumes the first state valid, checks the last one,
    then the intermediate ones midpoints first, and stops at the first invalid state.

    Args:
        si: the space information (a real-vector space over the robot's coordinates).
        checker: the collision checker that validates each state (its ``checks`` counts
            them, as for every other check).
        resolution: δ in metres.

    Attributes:
        bound: the :class:`DisplacementBound` that spaces the checks.
        resolution: δ in metres.
        checked: motions checked so far; ``invalid``: how many of them were invalid.

    Raises:
        PlanningError: δ not a positive finite number, or a space of the wrong dimension.
    """

    def __init__(self, si: ob.SpaceInformation, checker: CollisionChecker, resolution: float):
        super().__init__(si)
        check_workspace_resolution(resolution)
        robot = checker.robot
        space = si.getStateSpace()
        if space.getDimension() != robot.dof:
            raise PlanningError(
                f"the state space has {space.getDimension()} dimensions, {robot.name} has "
                f"{robot.dof} degrees of freedom"
            )
        self.checker = checker
        self.bound = DisplacementBound(robot)
        self.resolution = float(resolution)
        self._convert = StateConverter(space)
        self.checked = 0
        self.invalid = 0

    def segment_count(self, q1, q2) -> int:
        """Number of segments the motion ``q1 -> q2`` is checked in (states checked)."""
        return max(1, int(np.ceil(self.bound(q1, q2) / self.resolution)))

    def motion_valid(self, q1: np.ndarray, q2: np.ndarray) -> bool:
        """The check of :meth:`checkMotion` on configurations (dof,) (``q1`` assumed valid)."""
        self.checked += 1
        ok = self.checker.first_collision(motion_states(q1, q2, self.segment_count(q1, q2))) < 0
        self.invalid += not ok
        return ok

    def checkMotion(self, s1: ob.State, s2: ob.State) -> bool:  # noqa: N802 (OMPL's name)
        """True if the straight line from ``s1`` to ``s2`` is valid at every checked state."""
        return self.motion_valid(self._convert.to_array(s1), self._convert.to_array(s2))


class CSpaceMotionValidator(ob.MotionValidator):
    """OMPL's ``DiscreteMotionValidator``, with each motion's states checked in one call.

    The states are OMPL's: ``space.validSegmentCount(s1, s2)`` segments (the C-space
    distance over the longest valid segment, ``resolution`` × the space's maximum extent),
    the end first, then midpoints first, stopping at the first invalid state; ``s1`` is
    assumed valid. The checker counts the same states OMPL's validator would have checked.

    Args:
        si: the space information (a real-vector space over the robot's coordinates).
        checker: the collision checker behind the setup's validity checker.

    Attributes:
        checked: motions checked so far; ``invalid``: how many of them were invalid.
        per_state: None, or the validity checker (an ``ob.StateValidityChecker`` or a
            function of a state) that replaced ``checker``'s on the setup
            (:meth:`RobotSetup.setStateValidityChecker` sets it): states then go to it one
            by one, as OMPL's validator sends them.

    Raises:
        PlanningError: a space of the wrong dimension.
    """

    def __init__(self, si: ob.SpaceInformation, checker: CollisionChecker):
        super().__init__(si)
        space = si.getStateSpace()
        if space.getDimension() != checker.robot.dof:
            raise PlanningError(
                f"the state space has {space.getDimension()} dimensions, {checker.robot.name} "
                f"has {checker.robot.dof} degrees of freedom"
            )
        self.checker = checker
        self.per_state = None
        self._space = space
        self._convert = StateConverter(space)
        self.checked = 0
        self.invalid = 0

    def checkMotion(self, s1: ob.State, s2: ob.State) -> bool:  # noqa: N802 (OMPL's name)
        """True if the straight line from ``s1`` to ``s2`` is valid at every checked state."""
        self.checked += 1
        segments = int(self._space.validSegmentCount(s1, s2))
        q1, q2 = self._convert.to_array(s1), self._convert.to_array(s2)
        states = motion_states(q1, q2, segments)
        if self.per_state is not None:
            valid = getattr(self.per_state, "isValid", self.per_state)
            scratch = self._space.allocState()
            ok = all(valid(self._convert.to_state(q, scratch)) for q in states)
        else:
            ok = self.checker.first_collision(states) < 0
        self.invalid += not ok
        return ok
