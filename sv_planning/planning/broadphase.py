"""`BroadPhase`: which collision pairs of a geometry model may touch, for many states at once.

Every geometry of a Pinocchio :class:`~pinocchio.GeometryModel` (the robot's, on their
joints, and the scene's obstacles, fixed to the world) is bounded by an oriented box (its
Coal shape's local axis-aligned bounding box, carried by the geometry's placement) or, for
a sphere, by itself. The compiled kernel (``_collide.c``) replays the robot's kinematic
chain for each configuration, places the bounding volumes, and tests every collision pair
of the model: world axis-aligned boxes first, then the exact overlap test of the two
volumes (the separating-axis test of two oriented boxes, a sphere against a box, two
spheres). A pair whose volumes are apart cannot collide; only the others go to Coal.

Every half extent is widened by :data:`MARGIN` (and by the largest security margin of the
model's collision requests), so rounding in a different evaluation of the same placements
can never drop a pair that touches.
"""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin

from .._native import kernel
from ..errors import PlanningError
from ..robots import Robot

#: Metres added to every bounding volume's half extents: far above the rounding of the
#: placements (about 1e-15 m), far below any clearance that matters.
MARGIN = 1e-6

_collide = kernel("sv_planning.planning._collide")


def _bounds(shape: coal.CollisionGeometry) -> tuple[bool, np.ndarray, np.ndarray, float]:
    """(is a sphere, centre, half extents, radius) of a shape in its own frame."""
    if isinstance(shape, coal.Sphere):
        return True, np.zeros(3), np.full(3, shape.radius), float(shape.radius)
    if isinstance(shape, coal.Box):
        return False, np.zeros(3), np.asarray(shape.halfSide, dtype=np.float64).copy(), 0.0
    if isinstance(shape, coal.Cylinder):
        r, h = float(shape.radius), float(shape.halfLength)
        return False, np.zeros(3), np.array([r, r, h]), 0.0
    if isinstance(shape, coal.Capsule):
        r, h = float(shape.radius), float(shape.halfLength)
        return False, np.zeros(3), np.array([r, r, h + r]), 0.0
    if isinstance(shape, (coal.BVHModelBase, coal.ConvexBase)):
        points = np.asarray(
            shape.vertices() if isinstance(shape, coal.BVHModelBase) else shape.points(),
            dtype=np.float64,
        ).reshape(-1, 3)
        if len(points):
            lo, hi = points.min(axis=0), points.max(axis=0)
            return False, 0.5 * (lo + hi), 0.5 * (hi - lo), 0.0
    shape.computeLocalAABB()
    lo = np.asarray(shape.aabb_local.min_, dtype=np.float64)
    hi = np.asarray(shape.aabb_local.max_, dtype=np.float64)
    if not (np.isfinite(lo).all() and np.isfinite(hi).all()):
        raise PlanningError(
            f"a {type(shape).__name__} has no finite bounding box; collision checking needs "
            "bounded shapes (box, sphere, cylinder, capsule, mesh, convex)"
        )
    return False, 0.5 * (lo + hi), 0.5 * (hi - lo), 0.0


class BroadPhase:
    """Bounding-volume tests of every collision pair of ``geometry_model``.

    Args:
        robot: the robot whose joints move the geometries (``parentJoint`` indices are
            Pinocchio joints of ``robot.model``; 0 is the world).
        geometry_model: the robot's geometries and the obstacles, with the pairs to test.
        geometry_data: the data whose collision requests the narrow phase uses: their
            largest security margin is added to ``margin`` (a pair closer than it collides).
        margin: metres added to every half extent (default :data:`MARGIN`).

    Attributes:
        pairs: (P, 2) the geometry indices of each pair, in the model's pair order.
        margin: the widening used, in metres (``margin`` plus the largest security margin).
    """

    def __init__(
        self,
        robot: Robot,
        geometry_model: pin.GeometryModel,
        geometry_data: pin.GeometryData | None = None,
        margin: float = MARGIN,
    ):
        if not (isinstance(margin, (int, float)) and np.isfinite(margin) and margin >= 0):
            raise PlanningError(f"margin must be a non-negative number of metres, got {margin!r}")
        if geometry_data is not None:
            requests = geometry_data.collisionRequests
            margin += max((max(0.0, r.security_margin) for r in requests), default=0.0)
        joints = robot.kinematics.joints
        ints = [len(joints), geometry_model.ngeoms, len(geometry_model.collisionPairs), robot.dof]
        floats: list[np.ndarray] = []
        for jt in joints:
            ints += [jt.parent, int(jt.revolute), jt.coordinate]
            floats += [jt.rotation.reshape(9), jt.translation, jt.axis]
        for g in geometry_model.geometryObjects:
            sphere, centre, half, radius = _bounds(g.geometry)
            ints += [int(g.parentJoint), int(sphere)]
            floats += [
                np.asarray(g.placement.rotation).reshape(9),
                np.asarray(g.placement.translation),
                centre,
                half,
                [radius],
            ]
        self.pairs = np.array(
            [(p.first, p.second) for p in geometry_model.collisionPairs], dtype=np.int32
        ).reshape(-1, 2)
        ints += self.pairs.reshape(-1).tolist()
        self._ints = np.array(ints, dtype=np.int32)
        self._floats = np.ascontiguousarray(np.concatenate([np.ravel(f) for f in floats]))
        self.margin = float(margin)
        self._dof = robot.dof

    def __len__(self) -> int:
        return len(self.pairs)

    def candidates(self, q) -> np.ndarray:
        """Which pairs may touch: a boolean array (n, P) for configurations (n, dof)."""
        arr = np.ascontiguousarray(np.atleast_2d(q), dtype=np.float64)
        if arr.ndim != 2 or arr.shape[1] != self._dof:
            raise PlanningError(
                f"configurations must have shape (n, {self._dof}), got {np.shape(q)}"
            )
        out = np.empty((arr.shape[0], len(self.pairs)), dtype=np.uint8)
        _collide.candidates(self._ints, self._floats, arr, arr.shape[0], self.margin, out)
        return out.view(bool)

    def lists(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The pairs that may touch at configurations (n, dof) float64 C-contiguous.

        Returns ``(counts, pairs)``: (n,) how many pairs of each state may touch, and
        (n, P) whose row ``s`` starts with their indices (``pairs[s, :counts[s]]``). For
        motions: ``q`` is not validated beyond its size.
        """
        n = len(q)
        counts = np.empty(n, dtype=np.int32)
        pairs = np.empty((n, len(self.pairs)), dtype=np.int32)
        _collide.candidate_lists(self._ints, self._floats, q, n, self.margin, counts, pairs)
        return counts, pairs

    def first(self, q: np.ndarray) -> np.ndarray:
        """The pairs that may touch at one configuration (dof,) float64, as indices.

        The inner loop of planning: ``q`` is not validated beyond its size. Each call
        writes into an array of its own (OMPL's PRM checks states from a second thread).
        """
        found = np.empty(len(self.pairs), dtype=np.int32)
        count = _collide.first_candidates(self._ints, self._floats, q, self.margin, found)
        return found[:count]
