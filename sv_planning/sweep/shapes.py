"""Collision geometry as the voxel kernel sees it: spheres and convex polytopes.

Each Coal shape of a robot becomes one or more *parts*, each rigidly attached to a
collision geometry of the robot:

==================  ===========================================================
Coal shape          parts
==================  ===========================================================
``Box``             the box, a polytope (exact)
``Sphere``          the sphere (exact)
``Capsule``         a cylinder and two spheres: the union is exactly the capsule
``Cylinder``        a circumscribed prism, sides chosen from Δ (below)
``Convex``          its vertices' convex hull (exact for a convex shape)
``BVHModel`` mesh   its vertices' convex hull; with a :class:`~.decompose.Decomposition`,
                    a non-convex mesh's convex parts (CoACD), which hold every triangle
==================  ===========================================================

Two of these are approximations, both conservative (the part contains the shape):

* a cylinder of radius r is replaced by a prism with M sides whose faces touch it; its
  edges stand ``r (1/cos(pi/M) - 1)`` outside. M is the smallest multiple of 4 (at least
  16) that keeps this below ``PRISM_TOLERANCE`` · Δ (Δ/250: 0.1 mm at Δ = 2.5 cm), so
  the prism changes well under 1 % of the cubes (tested against Coal's exact test);
* a mesh is replaced by its convex hull. The Panda's collision meshes are convex (hull
  and mesh volumes agree to 0.05 %), so for them this is exact; for a non-convex mesh
  :func:`pack_robot` reports the hull's excess volume in ``Parts.hull_excess``. With
  ``decompose`` (:mod:`.decompose`), a mesh that is not convex is split into convex
  parts instead, each holding a share of the mesh's triangles, so that
  every cube the surface touches is still labeled (``Parts.decomposed`` counts its parts).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import coal
import numpy as np
from scipy.spatial import ConvexHull

from .._warn import warn
from ..errors import RobotDescriptionError
from ..robots.kinematics import compose
from .decompose import Decomposition, decompose_mesh

KIND_POLYTOPE = 0
KIND_SPHERE = 1

#: Relative excess volume of a mesh's convex hull above which the labeler warns.
HULL_WARNING = 0.01

#: How far (as a fraction of Δ) a cylinder's prism may stand outside the cylinder.
PRISM_TOLERANCE = 1 / 250


def prism_sides(radius: float, resolution: float) -> int:
    """Sides of the circumscribed prism for a cylinder of ``radius`` on a grid of Δ."""
    sides = 16
    while radius * (1 / np.cos(np.pi / sides) - 1) > PRISM_TOLERANCE * resolution:
        sides += 4
    return sides


@dataclass(frozen=True)
class Polytope:
    """A convex polytope: vertices, facets ``n·x <= d`` and edges with their two facets."""

    vertices: np.ndarray  # (V, 3)
    faces: np.ndarray  # (F, 4): unit normal, offset
    edges: np.ndarray  # (E, 4) int: vertex a, vertex b, face 1, face 2

    @property
    def volume(self) -> float:
        """Enclosed volume in m³."""
        return float(ConvexHull(self.vertices).volume)


def polytope_from_points(points: np.ndarray, what: str = "shape") -> Polytope:
    """The convex hull of ``points`` with coplanar triangles merged into facets."""
    points = np.asarray(points, dtype=np.float64)
    try:
        hull = ConvexHull(points)
    except Exception as exc:  # qhull raises its own error type for flat input
        raise RobotDescriptionError(f"{what} is flat or degenerate: {exc}") from exc
    keep = np.asarray(hull.vertices)
    remap = -np.ones(len(points), dtype=np.int64)
    remap[keep] = np.arange(len(keep))
    eq = hull.equations  # n·x + c <= 0 inside
    scale = np.abs(points).max() + 1.0
    keys = np.round(np.hstack([eq[:, :3], eq[:, 3:] / scale]), 9)
    _, face_of, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    inverse = inverse.reshape(-1)
    faces = np.hstack([eq[face_of, :3], -eq[face_of, 3:]])
    edges = set()
    for t, simplex in enumerate(hull.simplices):
        for k in range(3):
            u = hull.neighbors[t][k]
            if u < t:
                continue
            fa, fb = inverse[t], inverse[u]
            if fa == fb:
                continue  # an edge inside a merged facet
            a, b = (int(v) for v in np.delete(simplex, k))
            edges.add((int(remap[a]), int(remap[b]), int(fa), int(fb)))
    return Polytope(
        vertices=points[keep],
        faces=faces,
        edges=np.array(sorted(edges), dtype=np.int32).reshape(-1, 4),
    )


def box_polytope(half_sides) -> Polytope:
    """An axis-aligned box centred at the origin."""
    h = np.asarray(half_sides, dtype=np.float64)
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    return polytope_from_points(corners * h, "box")


def cylinder_polytope(radius: float, half_length: float, sides: int) -> Polytope:
    """A prism along z whose side faces touch the cylinder (so it contains the cylinder)."""
    r = radius / np.cos(np.pi / sides)
    angles = 2 * np.pi * (np.arange(sides) + 0.5) / sides
    ring = np.stack([r * np.cos(angles), r * np.sin(angles)], axis=1)
    points = np.vstack(
        [np.hstack([ring, np.full((sides, 1), z)]) for z in (-half_length, half_length)]
    )
    return polytope_from_points(points, "cylinder")


@dataclass(frozen=True)
class Part:
    """One sphere or polytope, fixed to collision geometry ``geometry`` at ``offset`` (3, 4)."""

    geometry: int
    offset: np.ndarray
    kind: int
    radius: float = 0.0
    polytope: Polytope | None = None


def _offset(translation=(0.0, 0.0, 0.0)) -> np.ndarray:
    m = np.zeros((3, 4))
    m[:, :3] = np.eye(3)
    m[:, 3] = translation
    return m


def shape_parts(
    index: int,
    shape,
    resolution: float,
    name: str = "shape",
    decompose: Decomposition | None = None,
) -> tuple[list[Part], float]:
    """Parts for one Coal shape, and the relative volume a convex hull adds to a mesh.

    With ``decompose``, a mesh that is not convex (``decompose.min_depth``) becomes its
    convex parts (:func:`.decompose.decompose_mesh`), every triangle inside one.
    """
    parts, excess, _ = _shape_parts(index, shape, resolution, name, decompose)
    return parts, excess


def _shape_parts(index, shape, resolution, name, decompose):
    """:func:`shape_parts`, and whether the mesh was split."""
    if isinstance(shape, coal.Sphere):
        return [Part(index, _offset(), KIND_SPHERE, radius=float(shape.radius))], 0.0, False
    if isinstance(shape, coal.Box):
        box = box_polytope(shape.halfSide)
        return [Part(index, _offset(), KIND_POLYTOPE, polytope=box)], 0.0, False
    if isinstance(shape, coal.Capsule):
        r, hl = float(shape.radius), float(shape.halfLength)
        prism = cylinder_polytope(r, hl, prism_sides(r, resolution))
        parts = [Part(index, _offset(), KIND_POLYTOPE, polytope=prism)]
        parts += [Part(index, _offset((0, 0, z)), KIND_SPHERE, radius=r) for z in (-hl, hl)]
        return parts, 0.0, False
    if isinstance(shape, coal.Cylinder):
        r = float(shape.radius)
        poly = cylinder_polytope(r, float(shape.halfLength), prism_sides(r, resolution))
        return [Part(index, _offset(), KIND_POLYTOPE, polytope=poly)], 0.0, False
    if isinstance(shape, coal.ConvexBase):
        points = np.array(shape.points(), dtype=np.float64).reshape(-1, 3)
        poly = polytope_from_points(points, name)
        return [Part(index, _offset(), KIND_POLYTOPE, polytope=poly)], 0.0, False
    if isinstance(shape, coal.BVHModelBase):
        points = np.array(shape.vertices(), dtype=np.float64).reshape(-1, 3)
        poly = polytope_from_points(points, f"mesh of {name}")
        mesh_volume = _mesh_volume(shape, points)
        # an open mesh encloses no volume to compare with: its excess is unknown (nan)
        excess = (
            max(poly.volume / mesh_volume - 1.0, 0.0) if mesh_volume > 0 else float("nan")
        )
        cover = None if decompose is None else decompose_mesh(shape, decompose)
        if cover is not None:
            return [
                Part(index, _offset(), KIND_POLYTOPE,
                     polytope=polytope_from_points(p, f"part {k} of mesh {name}"))
                for k, p in enumerate(cover.parts)
            ], excess, True  # fmt: skip
        return [Part(index, _offset(), KIND_POLYTOPE, polytope=poly)], excess, False
    raise RobotDescriptionError(
        f"collision geometry {name!r} is a {type(shape).__name__}; supported: Box, Sphere, "
        "Cylinder, Capsule, Convex and meshes"
    )


def _mesh_volume(mesh, points: np.ndarray) -> float:
    """The volume a closed mesh encloses; 0 for an open one.

    A mesh is open where an edge is not shared by exactly two triangles; its divergence sum
    is then no volume (OMPL.app's meshes are open).
    """
    tris = np.array(
        [[t[0], t[1], t[2]] for t in (mesh.tri_indices(i) for i in range(mesh.num_tris))],
        dtype=np.int64,
    )
    if tris.size == 0:
        return 0.0
    # positions, not indices: a mesh may repeat a vertex where its triangles meet
    _, ids = np.unique(np.round(points, 9), axis=0, return_inverse=True)
    corners = ids.reshape(-1)[tris]
    sides = [corners[:, [0, 1]], corners[:, [1, 2]], corners[:, [2, 0]]]
    edges = np.sort(np.concatenate(sides), axis=1)
    _, uses = np.unique(edges, axis=0, return_counts=True)
    if not np.all(uses == 2):
        return 0.0
    a, b, c = points[tris[:, 0]], points[tris[:, 1]], points[tris[:, 2]]
    return abs(float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum()) / 6.0)


@dataclass(frozen=True)
class Parts:
    """All parts of a robot, packed into the flat buffers the C kernel reads."""

    parts: tuple[Part, ...]
    geometry_index: np.ndarray  # (P,) which robot geometry each part rides on
    offsets: np.ndarray  # (P, 3, 4)
    buffers: tuple  # (kind, radius, vert_off, verts, face_off, faces, edge_off, edges)
    hull_excess: dict  # geometry name -> relative volume the convex hull adds
    decomposed: dict = field(default_factory=dict)  # geometry name -> its convex parts

    def __len__(self) -> int:
        return len(self.parts)


def pack_parts(
    parts: list[Part], hull_excess: dict | None = None, decomposed: dict | None = None
) -> Parts:
    """Pack parts into contiguous arrays (offsets into vertex, face and edge lists)."""
    kind = np.array([p.kind for p in parts], dtype=np.int32)
    radius = np.array([p.radius for p in parts], dtype=np.float64)
    verts, faces, edges = [], [], []
    vert_off, face_off, edge_off = [0], [0], [0]
    for p in parts:
        if p.polytope is not None:
            verts.append(p.polytope.vertices)
            faces.append(p.polytope.faces)
            edges.append(p.polytope.edges)
        vert_off.append(vert_off[-1] + (len(p.polytope.vertices) if p.polytope else 0))
        face_off.append(face_off[-1] + (len(p.polytope.faces) if p.polytope else 0))
        edge_off.append(edge_off[-1] + (len(p.polytope.edges) if p.polytope else 0))
    cat = lambda xs, w, dt: np.ascontiguousarray(  # noqa: E731
        np.vstack(xs) if xs else np.zeros((0, w)), dtype=dt
    )
    buffers = (
        kind,
        radius,
        np.array(vert_off, dtype=np.int32),
        cat(verts, 3, np.float64),
        np.array(face_off, dtype=np.int32),
        cat(faces, 4, np.float64),
        np.array(edge_off, dtype=np.int32),
        cat(edges, 4, np.int32),
    )
    return Parts(
        parts=tuple(parts),
        geometry_index=np.array([p.geometry for p in parts], dtype=np.intp),
        offsets=np.array([p.offset for p in parts]).reshape(-1, 3, 4),
        buffers=buffers,
        hull_excess=hull_excess or {},
        decomposed=decomposed or {},
    )


def pack_robot(robot, resolution: float, decompose: Decomposition | None = None) -> Parts:
    """Parts for every collision geometry of ``robot`` on a grid of cube side ``resolution``.

    With ``decompose``, non-convex meshes are split into convex parts (see :func:`shape_parts`).
    """
    parts: list[Part] = []
    excess = {}
    decomposed = {}
    for i, obj in enumerate(robot.collision_model.geometryObjects):
        ps, ex, split = _shape_parts(i, obj.geometry, resolution, obj.name, decompose)
        parts += ps
        if ex != 0:
            excess[obj.name] = ex
        if split:
            decomposed[obj.name] = len(ps)
        elif ex > HULL_WARNING:
            warn(
                f"mesh {obj.name!r} is not convex: its convex hull, which the labeler uses, "
                f"is {100 * ex:.1f} % larger; label with decompose=True (--decompose) to "
                "split it into convex parts"
            )
        elif np.isnan(ex):
            warn(
                f"mesh {obj.name!r} is open (not every edge joins two triangles), so how much "
                "its convex hull, which the labeler uses, adds is unknown; label with "
                "decompose=True (--decompose) to split it into convex parts"
            )
    if not parts:
        raise RobotDescriptionError(f"robot {robot.name!r} has no collision geometry")
    return pack_parts(parts, excess, decomposed)


def part_mounts(robot, parts: Parts) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each part's joint (P,) and its placement in that joint's frame, (P, 3, 3) and (P, 3).

    The geometry's placement on its joint composed with the part's offset on the geometry,
    once, so that a pose costs one composition per part (the torch backend uses it too).
    """
    joint, rot, pos = robot.geometry_mounts
    g = parts.geometry_index
    rot, pos = compose(rot[g], pos[g], parts.offsets[:, :, :3], parts.offsets[:, :, 3])
    return joint[g], rot, pos
