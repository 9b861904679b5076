"""Triangle meshes from files (Collada, OBJ, STL) and the free-flying body they describe.

:func:`read_mesh` returns a file's vertices and triangles in the file's own units (no
scaling: OMPL.app's meshes are about 100 units per body length and its problems use those
numbers as they are), in one of two frames:

* ``up="z"`` (the default): a right-handed **Z-up** frame, the file's declared up axis
  turned to +Z (for OBJ and STL, which declare none, the numbers as written);
* ``up="y"``: the frame Assimp loads into, and so **OMPL.app's**: a Collada file's up axis
  turned to +Y (``Z_UP``: ``(x, y, z) -> (x, z, -y)``); OBJ and STL as written. OMPL.app's
  ``.cfg`` bounds, starts, goals and ``.path`` states are in this frame: its Collada
  files say ``Z_UP`` and its scenes' bounding boxes equal the ``.cfg`` volumes only after
  this turn (``load_robot(FILE.cfg)`` uses it).

The formats:

* **Collada** (``.dae``) is read here (``xml.etree``): every ``<triangles>``,
  ``<polylist>``, ``<polygons>``, ``<trifans>`` and ``<tristrips>`` primitive (polygons
  as fans; ``<lines>`` give no triangles, only vertices of the centre) of
  every geometry the visual scene instantiates, through its nodes' ``<matrix>``,
  ``<translate>``, ``<rotate>`` and ``<scale>`` and ``<instance_node>`` references. Coal's
  ``MeshLoader`` is not used for Collada: it numbers the triangles of a node's second and
  later meshes from the node's first vertex (measured on Coal 3.0.3), which joins
  far-apart vertices of OMPL.app's scenes into room-sized triangles. The asset's
  ``<up_axis>`` is then rotated to Z-up, after the COLLADA 1.4 axes (right, up, in):

  ==========  ====================  ==============================
  up_axis     the file's axes       to Z-up: ``(x, y, z) ->``
  ==========  ====================  ==============================
  ``Z_UP``    (+X, +Z, -Y)          ``(x, y, z)`` (as written)
  ``Y_UP``    (+X, +Y, +Z)          ``(x, -z, y)``
  ``X_UP``    (-Y, +X, +Z)          ``(-y, -z, x)``
  ==========  ====================  ==============================

  ``<unit meter=...>`` is not applied (OMPL.app does not apply it either). With
  ``up="y"`` the Z-up result is then turned by ``(x, y, z) -> (x, z, -y)``
  (:data:`Z_UP_TO_Y_UP`), which for every up axis gives Assimp's frame.
* **OBJ** (``.obj``) is read here too: ``v`` and ``f`` lines (polygons as fans, negative
  indices counted from the end, ``v/vt/vn`` corners); the file's numbers as they are.
* **STL** (``.stl``, binary or ASCII) through ``coal.MeshLoader`` (one mesh a file, which
  it numbers correctly); the file's numbers as they are.

Vertices no triangle uses are dropped and identical positions merged. The body's centre
is the mean of the file's distinct corners as Assimp counts them (``TriangleMesh.centre``),
the point OMPL.app's states place.

:func:`mesh_body` builds the free-flying :class:`Robot` of a mesh: the L-shape's
configuration ``(x, y, z, yaw, pitch, roll)`` with ``R = Rz(yaw) · Ry(pitch) · Rx(roll)``,
the body frame at the centre ``c`` with the mesh's axes, so a configuration places
vertex ``v`` at ``p + R (v - c)``; positions bounded per axis by a box (OMPL.app's
``volume.min``/``volume.max``), angles by ±π. :func:`read_omplapp_robot` reads the robot
mesh and that box from an OMPL.app problem (``.cfg``).
"""

from __future__ import annotations

import configparser
import math
import os
import re
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import RobotDescriptionError
from .spec import check_position_bounds

#: File suffixes :func:`read_mesh` reads.
MESH_SUFFIXES = (".dae", ".obj", ".stl")

#: ``<up_axis>`` -> the rotation from the file's axes to Z-up (rows: new x, y, z).
UP_AXIS_TO_Z_UP = {
    "Z_UP": np.eye(3),
    "Y_UP": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]),
    "X_UP": np.array([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]]),
}

#: Z-up to Assimp's Y-up: ``(x, y, z) -> (x, z, -y)`` (rows: new x, y, z).
Z_UP_TO_Y_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])

#: ``read_mesh``'s frames: the file's up axis turned to +Z, or to +Y (Assimp, OMPL.app).
UP_CHOICES = ("z", "y")

#: The COLLADA primitives read: the first five give triangles, all give corners.
PRIMITIVES = ("triangles", "polylist", "polygons", "trifans", "tristrips", "lines", "linestrips")

#: Nested ``<instance_node>`` references followed at most this deep (a cycle is an error).
MAX_NODE_DEPTH = 64


@dataclass(frozen=True, eq=False)
class TriangleMesh:
    """A triangle mesh; unpacks as ``vertices, triangles = read_mesh(path)``.

    Attributes:
        vertices: ``(n, 3)`` float64, distinct positions used by a triangle.
        triangles: ``(m, 3)`` int64, indices into ``vertices``.
        centre: ``(3,)`` the vertex mean as OMPL.app (Assimp) counts vertices: the mean
            ``c = (1/K) Σ_k p_k`` over the file's distinct corners ``k`` (a position with
            its normal and texture coordinate, per primitive; see :func:`read_mesh`), the
            point OMPL.app's states place.
    """

    vertices: np.ndarray
    triangles: np.ndarray
    centre: np.ndarray

    def __iter__(self):
        return iter((self.vertices, self.triangles))

    @property
    def lower(self) -> np.ndarray:
        """The smallest coordinate on each axis, (3,)."""
        return self.vertices.min(axis=0)

    @property
    def upper(self) -> np.ndarray:
        """The largest coordinate on each axis, (3,)."""
        return self.vertices.max(axis=0)

    @property
    def largest_side(self) -> float:
        """The longest side of the axis-aligned bounding box, ``max_k (upper_k - lower_k)``."""
        return float(np.max(self.upper - self.lower))


def read_mesh(path: str | os.PathLike, up: str = "z") -> TriangleMesh:
    """The triangles of a Collada, OBJ or STL file (module docstring).

    Args:
        path: a ``.dae``, ``.obj`` or ``.stl`` file.
        up: ``"z"``: the file's up axis turned to +Z; ``"y"``: to +Y, the frame of Assimp
            and OMPL.app (a Collada file's ``Z_UP`` turned by ``(x, y, z) -> (x, z, -y)``).

    Raises:
        RobotDescriptionError: a file that is missing, of another type, unreadable, with no
            triangle, or with a non-finite coordinate; the message names the file.
    """
    path = Path(os.fspath(path))
    if up not in UP_CHOICES:
        raise RobotDescriptionError(
            f"mesh {path}: up must be one of {', '.join(map(repr, UP_CHOICES))}, got {up!r}"
        )
    if not path.is_file():
        raise RobotDescriptionError(f"mesh file not found: {path}")
    suffix = path.suffix.lower()
    if suffix not in MESH_SUFFIXES:
        raise RobotDescriptionError(
            f"mesh {path}: expected a Collada, OBJ or STL file ({', '.join(MESH_SUFFIXES)}), "
            f"got {suffix or 'no suffix'}"
        )
    try:
        if suffix == ".dae":
            vertices, triangles, corners = _read_collada(path)
            if up == "y":
                vertices = vertices @ Z_UP_TO_Y_UP.T
        elif suffix == ".obj":
            vertices, triangles, corners = _read_obj(path)
        else:
            vertices, triangles, corners = _read_with_coal(path)
    except RobotDescriptionError:
        raise
    except (OSError, ValueError, IndexError, KeyError, RuntimeError, ET.ParseError) as exc:
        raise RobotDescriptionError(f"cannot read mesh {path}: {_reason(exc)}") from exc
    return _clean(vertices, triangles, corners, path)


def _reason(exc: Exception) -> str:
    """The exception's message; of Coal's loader, its ``message:`` lines only."""
    text = str(exc)
    if "message:" not in text:
        return text
    text = text.split("message:", 1)[1].split("Hint:", 1)[0]
    return "; ".join(line.strip() for line in text.splitlines() if line.strip())


def _clean(vertices, triangles, corners, path) -> TriangleMesh:
    """Referenced vertices only, identical positions merged; refuses empty or non-finite."""
    vertices = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    triangles = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    if len(triangles) == 0:
        raise RobotDescriptionError(f"mesh {path} has no triangles")
    bad = triangles[(triangles < 0) | (triangles >= len(vertices))]
    if len(bad):
        raise RobotDescriptionError(
            f"mesh {path}: a triangle names vertex {int(bad[0])}; the mesh has vertices "
            f"0 to {len(vertices) - 1}"
        )
    used = np.unique(triangles)
    if not np.isfinite(vertices[used]).all():
        bad = used[~np.isfinite(vertices[used]).all(axis=1)][0]
        raise RobotDescriptionError(
            f"mesh {path}: vertex {int(bad)} is not finite ({vertices[bad].tolist()})"
        )
    unique, inverse = np.unique(vertices[used], axis=0, return_inverse=True)
    remap = np.empty(len(vertices), dtype=np.int64)
    remap[used] = inverse.reshape(-1)
    triangles = remap[triangles]
    if np.all(np.ptp(unique, axis=0) == 0):
        raise RobotDescriptionError(f"mesh {path} is a single point {unique[0].tolist()}")
    corners = np.asarray(corners, dtype=np.int64).reshape(-1)
    corners = corners[(corners >= 0) & (corners < len(vertices))]
    corners = corners[np.isfinite(vertices[corners]).all(axis=1)]
    centre = vertices[corners].mean(axis=0) if len(corners) else unique.mean(axis=0)
    return TriangleMesh(vertices=np.ascontiguousarray(unique), triangles=triangles, centre=centre)


# ---- Collada ---------------------------------------------------------------------------------


def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


def _children(element, name: str):
    return [c for c in element if _local(c.tag) == name]


def _child(element, name: str):
    for c in element:
        if _local(c.tag) == name:
            return c
    return None


def _numbers(text, dtype=np.float64) -> np.ndarray:
    return np.array((text or "").split(), dtype=dtype)


def collada_up_axis(path: str | os.PathLike) -> str:
    """The ``<asset><up_axis>`` of a Collada file (``Y_UP`` when absent, as COLLADA says)."""
    root = ET.parse(os.fspath(path)).getroot()
    return _up_axis(root, path)


def _up_axis(root, path) -> str:
    asset = _child(root, "asset")
    up = _child(asset, "up_axis") if asset is not None else None
    axis = (up.text or "").strip().upper() if up is not None else "Y_UP"
    if axis not in UP_AXIS_TO_Z_UP:
        raise RobotDescriptionError(
            f"mesh {path}: <up_axis> {axis!r} is not one of {', '.join(UP_AXIS_TO_Z_UP)}"
        )
    return axis


def _read_collada(path: Path) -> tuple[np.ndarray, np.ndarray]:
    root = ET.parse(path).getroot()
    if _local(root.tag) != "COLLADA":
        raise RobotDescriptionError(f"mesh {path} is not a COLLADA document (<{root.tag}>)")
    ids = {e.get("id"): e for e in root.iter() if e.get("id")}
    scene = _visual_scene(root, ids, path)
    geometries: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
    vertices: list[np.ndarray] = []
    triangles: list[np.ndarray] = []
    corners: list[np.ndarray] = []
    count = 0

    def visit(node, transform, depth):
        nonlocal count
        if depth > MAX_NODE_DEPTH:
            raise RobotDescriptionError(f"mesh {path}: <instance_node> nested too deep (a cycle?)")
        transform = transform @ _node_transform(node)
        for child in node:
            kind = _local(child.tag)
            if kind == "instance_geometry":
                gid = (child.get("url") or "").lstrip("#")
                if gid not in geometries:
                    geometries[gid] = _geometry(ids.get(gid), gid, path)
                v, t, c = geometries[gid]
                if len(t) or len(c):
                    vertices.append(v @ transform[:3, :3].T + transform[:3, 3])
                    triangles.append(t + count)
                    corners.append(c + count)
                    count += len(v)
            elif kind == "instance_node":
                target = ids.get((child.get("url") or "").lstrip("#"))
                if target is None:
                    raise RobotDescriptionError(
                        f"mesh {path}: <instance_node url={child.get('url')!r}> names no node"
                    )
                visit(target, transform, depth + 1)
            elif kind == "node":
                visit(child, transform, depth + 1)

    for node in _children(scene, "node"):
        visit(node, np.eye(4), 0)
    if not triangles:
        raise RobotDescriptionError(f"mesh {path} has no triangles")
    rotation = UP_AXIS_TO_Z_UP[_up_axis(root, path)]
    return np.vstack(vertices) @ rotation.T, np.vstack(triangles), np.concatenate(corners)


def _visual_scene(root, ids, path):
    scene = _child(root, "scene")
    instance = _child(scene, "instance_visual_scene") if scene is not None else None
    if instance is not None:
        found = ids.get((instance.get("url") or "").lstrip("#"))
        if found is not None:
            return found
    for library in _children(root, "library_visual_scenes"):
        for visual in _children(library, "visual_scene"):
            return visual
    raise RobotDescriptionError(f"mesh {path} has no <visual_scene>")


def _node_transform(node) -> np.ndarray:
    """The node's transform elements, composed in order (COLLADA: left to right)."""
    out = np.eye(4)
    for element in node:
        kind = _local(element.tag)
        m = np.eye(4)
        if kind == "matrix":
            m = _numbers(element.text).reshape(4, 4)
        elif kind == "translate":
            m[:3, 3] = _numbers(element.text)[:3]
        elif kind == "scale":
            m[:3, :3] = np.diag(_numbers(element.text)[:3])
        elif kind == "rotate":
            x, y, z, degrees = _numbers(element.text)[:4]
            m[:3, :3] = _axis_angle(np.array([x, y, z]), math.radians(degrees))
        else:
            continue
        out = out @ m
    return out


def _axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues: ``R = I + sin θ K + (1 - cos θ) K²`` for the unit axis's cross matrix K."""
    n = np.linalg.norm(axis)
    if n == 0:
        return np.eye(3)
    x, y, z = axis / n
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * (k @ k)


def _geometry(element, gid, path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions, triangles and corners of one ``<geometry>``'s ``<mesh>``.

    The corners are the position index of each distinct corner of each primitive: a
    corner is the row of all the primitive's input indices (position, normal, texture
    coordinate, ...), so a position shared by faces with other normals counts once a
    normal, as Assimp's importer with ``JoinIdenticalVertices`` counts the vertices of
    each of its meshes (one a primitive). ``<lines>`` and ``<linestrips>`` give corners
    but no triangles: Assimp keeps them as meshes of their own, whose vertices enter
    OMPL.app's centre but not its collision checks. Distinct index rows, not distinct
    values, and the lines counted: measured on OMPL.app's meshes, this is the centre its
    paths place (every state of its ten paths with a world collision-free; comparing
    values instead leaves 113 of spirelli's 172 states in collision, leaving out the lines
    21 of alpha-1.1's 102 and 17 of Twistycooler's 105).
    """
    if element is None or _local(element.tag) != "geometry":
        raise RobotDescriptionError(
            f"mesh {path}: <instance_geometry url='#{gid}'> names no geometry"
        )
    empty = np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64), np.zeros(0, dtype=np.int64)
    mesh = _child(element, "mesh")
    if mesh is None:
        return empty
    sources = {}
    for source in _children(mesh, "source"):
        array = _child(source, "float_array")
        technique = _child(source, "technique_common")
        accessor = _child(technique, "accessor") if technique is not None else None
        stride = int(accessor.get("stride", 1)) if accessor is not None else 3
        values = _numbers(array.text if array is not None else "")
        sources[source.get("id")] = values.reshape(-1, stride)[:, :4]
    vertices_of = {}
    for vertices in _children(mesh, "vertices"):
        for put in _children(vertices, "input"):
            if put.get("semantic") == "POSITION":
                vertices_of[vertices.get("id")] = (put.get("source") or "").lstrip("#")
    positions = None
    parts = []
    corners_of = []
    for primitive in mesh:
        kind = _local(primitive.tag)
        if kind not in PRIMITIVES:
            continue
        inputs = _children(primitive, "input")
        if not inputs:
            continue
        stride = max(int(put.get("offset", 0)) for put in inputs) + 1
        offset = source_id = None
        for put in inputs:
            if put.get("semantic") in ("VERTEX", "POSITION"):
                offset = int(put.get("offset", 0))
                ref = (put.get("source") or "").lstrip("#")
                source_id = vertices_of.get(ref, ref)
        if offset is None:
            continue
        if source_id not in sources:
            raise RobotDescriptionError(
                f"mesh {path}: geometry {gid!r} names no positions {source_id!r}"
            )
        if positions is None:
            positions = source_id
        elif positions != source_id:  # primitives on other position arrays: keep them apart
            raise RobotDescriptionError(
                f"mesh {path}: geometry {gid!r} draws from two position arrays"
            )
        rows = []
        if kind in ("lines", "linestrips"):  # no triangles, but vertices of the centre
            for p in _children(primitive, "p"):
                rows.append(_numbers(p.text, np.int64).reshape(-1, stride))
        elif kind == "triangles":
            p = _numbers(getattr(_child(primitive, "p"), "text", ""), np.int64)
            rows.append(p.reshape(-1, stride))
            parts.append(rows[-1][:, offset].reshape(-1, 3))
        elif kind == "polylist":
            counts = _numbers(getattr(_child(primitive, "vcount"), "text", ""), np.int64)
            p = _numbers(getattr(_child(primitive, "p"), "text", ""), np.int64)
            rows.append(p.reshape(-1, stride))
            parts.append(_fans(rows[-1][:, offset], counts))
        else:  # polygons, trifans: one <p> a polygon (fan); tristrips: one strip a <p>
            for p in _children(primitive, "p"):
                rows.append(_numbers(p.text, np.int64).reshape(-1, stride))
                corners = rows[-1][:, offset]
                if kind == "tristrips":
                    parts.append(_strip(corners))
                else:
                    parts.append(_fans(corners, np.array([len(corners)])))
        if rows:
            rows = np.vstack(rows)
            corners_of.append(np.unique(rows, axis=0)[:, offset])
    if positions is None or not corners_of:
        return empty
    triangles = np.vstack(parts) if parts else np.zeros((0, 3), dtype=np.int64)
    return sources[positions][:, :3], triangles, np.concatenate(corners_of)


def _fans(corners: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """Polygons of ``counts`` corners each as triangle fans ``(c0, ck, ck+1)``."""
    out = []
    start = 0
    for n in counts.tolist():
        poly = corners[start : start + n]
        start += n
        for k in range(1, n - 1):
            out.append((poly[0], poly[k], poly[k + 1]))
    return np.array(out, dtype=np.int64).reshape(-1, 3)


def _strip(corners: np.ndarray) -> np.ndarray:
    out = [
        (corners[k], corners[k + 1], corners[k + 2]) if k % 2 == 0
        else (corners[k + 1], corners[k], corners[k + 2])
        for k in range(len(corners) - 2)
    ]  # fmt: skip
    return np.array(out, dtype=np.int64).reshape(-1, 3)


# ---- OBJ and STL ----------------------------------------------------------------------------


def _read_obj(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``v`` and ``f`` lines; corners: one per distinct ``v/vt/vn`` text of the faces."""
    vertices: list[list[float]] = []
    triangles: list[tuple[int, int, int]] = []
    corners: dict[str, int] = {}
    with open(path, encoding="utf-8", errors="replace") as f:
        for number, line in enumerate(f, 1):
            fields = line.split()
            if not fields:
                continue
            if fields[0] == "v":
                if len(fields) < 4:
                    raise RobotDescriptionError(f"mesh {path} line {number}: a vertex needs x y z")
                vertices.append([float(x) for x in fields[1:4]])
            elif fields[0] == "f":
                face = []
                for corner in fields[1:]:
                    k = int(corner.split("/")[0])
                    index = k - 1 if k > 0 else len(vertices) + k
                    if not 0 <= index < len(vertices):
                        raise RobotDescriptionError(
                            f"mesh {path} line {number}: face corner {corner!r} names no vertex "
                            f"(the file has {len(vertices)} so far)"
                        )
                    face.append(index)
                    corners.setdefault(corner, index)
                for k in range(1, len(face) - 1):
                    triangles.append((face[0], face[k], face[k + 1]))
    return (
        np.array(vertices, dtype=np.float64).reshape(-1, 3),
        np.array(triangles, dtype=np.int64).reshape(-1, 3),
        np.array(list(corners.values()), dtype=np.int64),
    )


def _read_with_coal(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """STL through Coal; corners: one per distinct (position, facet normal)."""
    import coal

    model = coal.MeshLoader().load(os.fspath(path))
    vertices = np.array(model.vertices(), dtype=np.float64).reshape(-1, 3)
    triangles = np.array(
        [[t[0], t[1], t[2]] for t in (model.tri_indices(i) for i in range(model.num_tris))],
        dtype=np.int64,
    ).reshape(-1, 3)
    if len(triangles) == 0 or len(vertices) == 0 or triangles.max() >= len(vertices):
        return vertices, triangles, np.zeros(0, dtype=np.int64)
    v = vertices[triangles]
    normal = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    with np.errstate(invalid="ignore", divide="ignore"):
        normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    keys = np.hstack([triangles.reshape(-1, 1), np.repeat(np.round(normal, 6), 3, axis=0)])
    corners = np.unique(keys, axis=0)[:, 0].astype(np.int64)
    return vertices, triangles, corners


# ---- the body --------------------------------------------------------------------------------


def mesh_bvh(vertices: np.ndarray, triangles: np.ndarray):
    """A ``coal.BVHModelOBBRSS`` of the triangles (Coal's mesh shape for exact tests)."""
    import coal

    vertices = np.ascontiguousarray(vertices, dtype=np.float64)
    triangles = np.ascontiguousarray(triangles, dtype=np.int64)
    model = coal.BVHModelOBBRSS()
    model.beginModel(len(triangles), len(vertices))
    model.addVertices(vertices)
    model.addTriangles(triangles)
    model.endModel()
    return model


def mesh_body(
    path: str | os.PathLike,
    lower: Sequence[float],
    upper: Sequence[float],
    name: str | None = None,
    up: str = "z",
):
    """The free-flying :class:`Robot` of a mesh (module docstring), positions in the box.

    The collision geometry is the mesh as one ``coal.BVHModelOBBRSS``, its vertices
    ``v - c`` about the vertex mean ``c``; the robot's spec records the mesh and the box
    (:class:`RobotSpec` ``mesh`` and ``position_bounds``) with a content hash of the
    mesh file's bytes and the box.

    Args:
        path: a ``.dae``, ``.obj`` or ``.stl`` file.
        lower: the smallest x, y, z of the body's centre (OMPL.app's ``volume.min``).
        upper: the largest x, y, z (``volume.max``).
        name: the robot's name (default: the file's stem).
        up: the frame (:func:`read_mesh`): ``"z"`` the file's up axis to +Z, ``"y"``
            OMPL.app's (Assimp's) frame, the one its ``.cfg`` bounds and paths use.

    Raises:
        RobotDescriptionError: a bad mesh (:func:`read_mesh`) or bounds.
    """
    import pinocchio as pin

    from .rigid_body import rigid_body
    from .spec import RobotSpec, mesh_hash

    lower, upper = check_position_bounds((lower, upper))
    mesh = read_mesh(path, up)
    centred = mesh.vertices - mesh.centre
    name = name or Path(os.fspath(path)).stem
    robot = rigid_body(
        name,
        [(Path(os.fspath(path)).name, mesh_bvh(centred, mesh.triangles), pin.SE3.Identity())],
        position_bounds=(lower, upper),
    )
    robot.source = os.path.abspath(os.fspath(path))
    robot.spec = RobotSpec(
        name=name,
        mesh=os.fspath(path),
        position_bounds=(lower, upper),
        mesh_up=up,
        sha256=mesh_hash(path, (lower, upper), up),
    )
    return robot


# ---- OMPL.app problems ------------------------------------------------------------------------


@dataclass(frozen=True)
class OmplappRobot:
    """The robot of an OMPL.app problem (``.cfg``): its mesh and its position box.

    The box is in OMPL.app's frame: read the mesh with ``up="y"`` (:func:`read_mesh`).

    Attributes:
        mesh: the ``[problem] robot`` file, as an absolute path (relative to the cfg's folder).
        lower: ``volume.min.x``, ``.y``, ``.z``.
        upper: ``volume.max.x``, ``.y``, ``.z``.
    """

    mesh: str
    lower: tuple[float, float, float]
    upper: tuple[float, float, float]


def read_omplapp_robot(cfg: str | os.PathLike) -> OmplappRobot:
    """The robot mesh and ``volume.min``/``volume.max`` of an OMPL.app ``.cfg`` file.

    Reads only ``[problem] robot`` and the six volume keys; the full problem (world, start,
    goal) is :mod:`sv_planning.planning`'s to read.

    Raises:
        RobotDescriptionError: a missing or malformed file, a missing key or a bad number;
            the message names the file and the key.
    """
    cfg = Path(os.fspath(cfg))
    if not cfg.is_file():
        raise RobotDescriptionError(f"OMPL.app problem file not found: {cfg}")
    # OMPL.app's own files repeat keys ([planner] of Home.cfg) and leave values empty
    parser = configparser.ConfigParser(strict=False, allow_no_value=True, interpolation=None)
    try:
        parser.read(cfg, encoding="utf-8")
    except (configparser.Error, UnicodeDecodeError) as exc:
        raise RobotDescriptionError(f"cannot read OMPL.app problem {cfg}: {exc}") from exc
    if not parser.has_section("problem"):
        raise RobotDescriptionError(f"OMPL.app problem {cfg} has no [problem] section")
    problem = parser["problem"]
    robot = problem.get("robot", "").strip()
    if not robot:
        raise RobotDescriptionError(f"OMPL.app problem {cfg}: [problem] has no robot = MESH")
    bounds = []
    for end in ("min", "max"):
        triple = []
        for axis in "xyz":
            key = f"volume.{end}.{axis}"
            text = problem.get(key)
            if text is None:
                raise RobotDescriptionError(
                    f"OMPL.app problem {cfg}: [problem] has no {key} (the robot's position box)"
                )
            try:
                triple.append(float(text))
            except ValueError as exc:
                raise RobotDescriptionError(
                    f"OMPL.app problem {cfg}: {key} = {text!r} is not a number"
                ) from exc
        bounds.append(tuple(triple))
    lower, upper = check_position_bounds(bounds, f"OMPL.app problem {cfg}: volume.min/max")
    mesh = Path(robot) if os.path.isabs(robot) else cfg.parent / robot
    return OmplappRobot(mesh=os.path.abspath(mesh), lower=lower, upper=upper)


def is_mesh_path(path) -> bool:
    """Whether ``path`` names a mesh file by its suffix (:data:`MESH_SUFFIXES`)."""
    if not isinstance(path, (str, os.PathLike)):
        return False
    return Path(os.fspath(path)).suffix.lower() in MESH_SUFFIXES


_CFG = re.compile(r"\.cfg$", re.IGNORECASE)


def is_omplapp_cfg(path) -> bool:
    """Whether ``path`` names an OMPL.app problem file (``.cfg``)."""
    return isinstance(path, (str, os.PathLike)) and bool(_CFG.search(os.fspath(path)))
