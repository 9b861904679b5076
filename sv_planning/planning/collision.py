"""Collision checking of a robot against itself and a scene, with Pinocchio and Coal.

The robot's :class:`~pinocchio.GeometryModel` (self-collision pairs already pruned by the
SRDF and by adjacency) is copied, the scene's obstacles are added as geometries fixed to the
world, and one pair is added for every moving robot geometry and every obstacle. Geometries
fixed to the world on the robot's side (the Panda's ``panda_link0``) are not paired with the
scene: they never move, and a base standing on a table would make every state invalid.

Two ways to answer, the second never valid where the first collides:

- the exact check (``exact=True``): one ``pinocchio.computeCollisions`` over every pair, as
  planning here did before the broad phase; the reference;
- the default: a :class:`~sv_planning.planning.broadphase.BroadPhase` (bounding volumes of
  every pair, in a compiled kernel, many states at once) finds the pairs that may touch,
  and Coal's narrow phase (``pinocchio.computeCollision``) runs on those pairs only, on
  the same geometry, with a security margin of :data:`SAFETY_MARGIN` (3 µm). A pair the
  broad phase drops has its bounding volumes apart, widened by more than that margin, so
  its geometries cannot touch. A mesh is first tested as its convex hull (Coal's GJK on a
  ``Convex``, a few µs, where the mesh's BVH takes tens near an obstacle): the hull holds
  the mesh, so a hull apart (by :data:`HULL_MARGIN`) is a mesh apart, and only a hull that
  touches goes on to the mesh itself. Against a mesh obstacle (a
  :class:`~sv_planning.planning.scene.Mesh`, such as an OMPL.app world, one BVH the broad
  phase bounds by its box) the robot's mesh goes to Coal's BVH-against-BVH test directly:
  a hull against a world's triangles costs one GJK call a leaf, more than the two BVHs
  (``python -m benchmarks.planning.omplapp_collision`` measures both).

Why the margin, and no cached GJK guess: Pinocchio's collision requests let Coal's GJK
start from the guess its last call on the same pair left (``enable_cached_gjk_guess``), so
the exact check's answer depends on the states checked before it. Within a micrometre of
contact it goes both ways (``python -m benchmarks.planning.collision_speed`` counts it on
states bisected to contact), and it was seen to miss a collision 3.75 cm deep (the iiwa in
the cage scene, one of 2 000 uniform states, found at once by a fresh check of that state).
The default check starts GJK afresh on every call, so its answer is a function of the state
alone, and adds the margin, so that it calls a state colliding wherever GJK's tolerance could
let the exact check call it so; a free state is called colliding only when some pair is
closer than :data:`SAFETY_MARGIN`.

Motions are checked in one call (:meth:`CollisionChecker.first_collision`): the broad phase
runs over the motion's states in growing chunks, in the order the caller gives, and the
narrow phase stops at the first collision.
"""

from __future__ import annotations

import threading
import warnings
import weakref

import coal
import numpy as np
import pinocchio as pin

from ..robots import Robot
from .broadphase import BroadPhase
from .scene import Scene

#: Metres of clearance below which the default check calls a pair colliding (Coal's
#: ``security_margin``): three times Coal's GJK tolerance (1e-6), so that the two checks'
#: errors together cannot make the exact check collide where this one is free; far below
#: any clearance planning uses.
SAFETY_MARGIN = 3e-6

#: The convex-hull stage's margin: larger than the mesh's by more than GJK's tolerance, so
#: that a hull GJK finds apart leaves its mesh apart by more than :data:`SAFETY_MARGIN`.
HULL_MARGIN = 2 * SAFETY_MARGIN

#: The convex hulls of each robot's meshes, by geometry index, built once per robot.
_HULLS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def mesh_hulls(robot: Robot) -> dict[int, coal.ConvexBase]:
    """The convex hull of each mesh geometry of ``robot``, by its index (Coal's qhull).

    Built on the first call for a robot and kept while the robot lives. A mesh whose hull
    cannot be built is left out (it is then tested as the mesh alone).
    """
    if robot not in _HULLS:
        hulls = {}
        for k, g in enumerate(robot.collision_model.geometryObjects):
            if isinstance(g.geometry, coal.BVHModelBase):
                try:
                    g.geometry.buildConvexHull(True, "Qt")
                    hulls[k] = g.geometry.convex
                except (RuntimeError, ValueError):  # pragma: no cover - a degenerate mesh
                    continue
        _HULLS[robot] = hulls
    return _HULLS[robot]


def _no_cached_guess(data: pin.GeometryData, margin: float) -> None:
    """Every request of ``data``: GJK from its default guess, security margin + ``margin``."""
    with warnings.catch_warnings():  # Coal's flag is deprecated, but it is what Pinocchio sets
        warnings.simplefilter("ignore", DeprecationWarning)
        for request in data.collisionRequests:
            request.enable_cached_gjk_guess = False
            request.gjk_initial_guess = coal.GJKInitialGuess.DefaultGuess
            request.security_margin = request.security_margin + margin


#: How the narrow phase tests a pair (:meth:`CollisionChecker._hull_stage`): no hull in it,
#: a robot mesh's hull first, or a robot mesh against a mesh obstacle directly.
PLAIN, HULL, MESH = 0, 1, 2

#: States per broad-phase call when a motion is checked: the first chunk is small (the
#: first states checked are the likeliest to collide), then each chunk is four times the last.
FIRST_CHUNK = 4


class CollisionChecker:
    """``is_valid(q)``: no self-collision and no collision with the scene.

    Args:
        robot: the robot.
        scene: the obstacles (None: none).
        exact: True for the reference check, one ``computeCollisions`` over every pair;
            False (the default) for the broad phase then Coal on the pairs it keeps, with a
            3 µm margin and no cached GJK guess (never valid where the exact check
            collides; many times faster).

    Attributes:
        robot: the robot.
        scene: the obstacles.
        geometry_model: robot geometries followed by one geometry per obstacle.
        exact: which check runs.
        broad_phase: the :class:`BroadPhase` over ``geometry_model``'s pairs (None when exact).
        checks: the number of configurations checked so far.
        narrow_pairs: the pair tests handed to Coal so far (all of the model's pairs for
            each exact check; a hull and then its mesh count as two).
    """

    def __init__(self, robot: Robot, scene: Scene | None = None, *, exact: bool = False):
        self.robot = robot
        self.scene = scene if scene is not None else Scene()
        gm = robot.collision_model.copy()
        robot_geoms = [k for k, g in enumerate(gm.geometryObjects) if g.parentJoint != 0]
        self.obstacle_ids = []
        for ob in self.scene.obstacles:
            geom = pin.GeometryObject(f"scene/{ob.name}", 0, 0, ob.pose.se3(), ob.coal_shape())
            self.obstacle_ids.append(gm.addGeometryObject(geom))
        for k in robot_geoms:
            for j in self.obstacle_ids:
                gm.addCollisionPair(pin.CollisionPair(k, j))
        self.geometry_model = gm
        self.exact = bool(exact)
        self._data = robot.model.createData()
        self._geom_data = pin.GeometryData(gm)
        self._direct = robot.model.nq == robot.dof
        self.broad_phase = None
        self._hull_model = self._hull_data = None
        if not self.exact:
            _no_cached_guess(self._geom_data, SAFETY_MARGIN)
            self.broad_phase = BroadPhase(robot, gm, self._geom_data)
            self._hull_stage(robot)
        # the narrow phase is several calls on shared Pinocchio data; OMPL's PRM checks
        # states from two threads, whose Python calls may interleave between them
        self._lock = threading.Lock()
        self.checks = 0
        self.narrow_pairs = 0

    def _hull_stage(self, robot: Robot) -> None:
        """A copy of the geometry model with each mesh replaced by its hull, if any is.

        Per pair, :attr:`_stage` says how the narrow phase tests it: :data:`PLAIN` (no hull
        stands in: the copy's geometries are the model's), :data:`HULL` (a hull first, the
        meshes only where it touches), or :data:`MESH` (a robot mesh against a mesh obstacle,
        such as an OMPL.app world: the two BVHs at once, which Coal answers faster than a
        hull against the world's triangles, one GJK call a leaf).
        """
        hulls = mesh_hulls(robot)
        if not hulls:
            return
        hm = self.geometry_model.copy()
        for k, hull in hulls.items():
            hm.geometryObjects[k].geometry = hull
        hd = pin.GeometryData(hm)
        _no_cached_guess(hd, HULL_MARGIN)
        geoms = self.geometry_model.geometryObjects
        stage = []
        for p in self.geometry_model.collisionPairs:
            if p.first not in hulls and p.second not in hulls:
                stage.append(PLAIN)
                continue
            other = [g for g in (p.first, p.second) if g not in hulls]
            bvh = other and isinstance(geoms[other[0]].geometry, coal.BVHModelBase)
            stage.append(MESH if bvh else HULL)
        #: per pair: how the narrow phase tests it (PLAIN, HULL or MESH)
        self._stage = stage
        self._hull_model, self._hull_data = hm, hd

    def __repr__(self) -> str:
        return (
            f"CollisionChecker({self.robot.name!r}, obstacles={len(self.scene)}, "
            f"pairs={len(self.geometry_model.collisionPairs)}, exact={self.exact})"
        )

    def is_valid(self, q) -> bool:
        """True if configuration ``q`` (dof,) is free of self- and scene collisions.

        ``q`` is not validated (this is the inner loop of planning): pass float64 (dof,).
        """
        self.checks += 1
        if self.exact:
            qp = q if self._direct else self.robot.to_pinocchio(q)
            self.narrow_pairs += len(self.geometry_model.collisionPairs)
            return not pin.computeCollisions(
                self.robot.model, self._data, self.geometry_model, self._geom_data, qp, True
            )
        try:
            pairs = self.broad_phase.first(q)
        except (BufferError, ValueError, TypeError):  # not a contiguous float64 (dof,)
            q = np.ascontiguousarray(q, dtype=np.float64)
            pairs = self.broad_phase.first(q)
        return not len(pairs) or self._narrow(q, pairs)

    def _narrow(self, q, pairs) -> bool:
        """Coal on ``pairs`` (indices) at ``q``: True if none of them collides."""
        with self._lock:
            return self._narrow_locked(q, pairs)

    def _narrow_locked(self, q, pairs) -> bool:
        gm, gd = self.geometry_model, self._geom_data
        qp = q if self._direct else self.robot.to_pinocchio(q)
        compute = pin.computeCollision
        if self._hull_model is None:
            pin.updateGeometryPlacements(self.robot.model, self._data, gm, gd, qp)
            for done, k in enumerate(pairs.tolist(), start=1):
                if compute(gm, gd, k):
                    self.narrow_pairs += done
                    return False
            self.narrow_pairs += len(pairs)
            return True
        hm, hd, stage = self._hull_model, self._hull_data, self._stage
        model, data, update = self.robot.model, self._data, pin.updateGeometryPlacements
        hulls_placed = meshes_placed = moved = False
        for k in pairs.tolist():
            self.narrow_pairs += 1
            how = stage[k]
            if how != MESH:
                if not hulls_placed:  # the kinematics at q, once, then the hulls' placements
                    update(model, data, hm, hd, *(() if moved else (qp,)))
                    hulls_placed = moved = True
                if not compute(hm, hd, k):
                    continue
                if how == PLAIN:
                    return False
                self.narrow_pairs += 1
            if not meshes_placed:
                update(model, data, gm, gd, *(() if moved else (qp,)))
                meshes_placed = moved = True
            if compute(gm, gd, k):
                return False
        return True

    def valid(self, q) -> np.ndarray:
        """Validity of many configurations (n, dof) as a boolean array (n,)."""
        arr = np.ascontiguousarray(self.robot.check_configurations(q))
        if self.exact:
            return np.fromiter((self.is_valid(row) for row in arr), dtype=bool, count=len(arr))
        self.checks += len(arr)
        flags = self.broad_phase.candidates(arr)
        out = np.ones(len(arr), dtype=bool)
        for i in np.flatnonzero(flags.any(axis=1)):
            out[i] = self._narrow(arr[i], np.flatnonzero(flags[i]))
        return out

    def first_collision(self, q) -> int:
        """The index of the first configuration of ``q`` (n, dof) that collides, or -1.

        The configurations are checked in the order given and the check stops at the first
        collision: :attr:`checks` grows by the configurations checked, as a loop of
        :meth:`is_valid` would count them. ``q`` is not validated (motions are built from
        valid states): pass float64 (n, dof).
        """
        arr = np.ascontiguousarray(q, dtype=np.float64)
        n = len(arr)
        if self.exact:
            for i, row in enumerate(arr):
                if not self.is_valid(row):
                    return i
            return -1
        start, chunk = 0, FIRST_CHUNK
        while start < n:
            stop = min(n, start + chunk)
            counts, pairs = self.broad_phase.lists(arr[start:stop])
            for i in np.flatnonzero(counts).tolist():
                if not self._narrow(arr[start + i], pairs[i, : counts[i]]):
                    self.checks += i + 1
                    return start + i
            self.checks += stop - start
            start, chunk = stop, 4 * chunk
        return -1

    def motion_valid(self, q1, q2, resolution: float) -> bool:
        """True if the straight line from ``q1`` to ``q2`` is valid at every ``resolution`` step.

        ``resolution`` is a C-space (Euclidean) distance between checked states; the states
        are checked from ``q1`` to ``q2``.
        """
        a, b = np.asarray(q1, dtype=np.float64), np.asarray(q2, dtype=np.float64)
        steps = max(1, int(np.ceil(np.linalg.norm(b - a) / resolution)))
        t = np.linspace(0.0, 1.0, steps + 1)[:, None]
        return self.first_collision(a + t * (b - a)) < 0
