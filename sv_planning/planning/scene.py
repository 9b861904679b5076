"""Scenes of obstacles, and planning problems (a scene with a start and a goal).

An obstacle is a primitive (box, sphere, cylinder) or a triangle mesh (:class:`Mesh`, the
worlds of OMPL.app's problems). Primitives follow MoveIt's ``shape_msgs/SolidPrimitive``: a
box is centred on its pose with side lengths ``(x, y, z)``; a sphere has a radius; a
cylinder is centred on its pose with its axis along the pose's z axis, and MoveIt lists its
dimensions as ``[height, radius]``. Poses are a position and a unit quaternion
``(x, y, z, w)`` in the robot's base frame.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import ClassVar

import coal
import numpy as np
import pinocchio as pin

from ..errors import SceneError


def _finite_tuple(values, n: int, what: str) -> tuple[float, ...]:
    try:
        out = tuple(float(v) for v in values)
    except (TypeError, ValueError) as exc:
        raise SceneError(f"{what} must be {n} numbers, got {values!r}") from exc
    if len(out) != n or not all(math.isfinite(v) for v in out):
        raise SceneError(f"{what} must be {n} finite numbers, got {values!r}")
    return out


@dataclass(frozen=True)
class Pose:
    """A rigid placement: ``position`` (m) and ``orientation`` as a quaternion ``(x, y, z, w)``.

    The quaternion is normalised on construction; a zero quaternion is an error.
    """

    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    orientation: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _finite_tuple(self.position, 3, "position"))
        quat = _finite_tuple(self.orientation, 4, "orientation (x, y, z, w)")
        norm = math.sqrt(sum(v * v for v in quat))
        if norm < 1e-9:
            raise SceneError(f"orientation {quat} is not a rotation: its norm is zero")
        object.__setattr__(self, "orientation", tuple(v / norm for v in quat))

    def rotation(self) -> np.ndarray:
        """The 3×3 rotation matrix of the quaternion."""
        x, y, z, w = self.orientation
        return np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
            ]
        )

    def se3(self) -> pin.SE3:
        """The pose as a Pinocchio ``SE3``."""
        return pin.SE3(self.rotation(), np.array(self.position))

    def compose(self, inner: Pose) -> Pose:
        """``self ∘ inner``: ``inner`` expressed in the frame of ``self``, brought to the world."""
        m = self.se3() * inner.se3()
        q = pin.Quaternion(m.rotation)
        return Pose(tuple(m.translation), (q.x, q.y, q.z, q.w))

    @classmethod
    def from_rpy(cls, position, roll: float = 0.0, pitch: float = 0.0, yaw: float = 0.0) -> Pose:
        """A pose from a position and ``R = Rz(yaw) Ry(pitch) Rx(roll)``."""
        q = pin.Quaternion(pin.rpy.rpyToMatrix(roll, pitch, yaw))
        return cls(tuple(position), (q.x, q.y, q.z, q.w))


@dataclass(frozen=True)
class Obstacle:
    """Base of the primitive obstacles; ``name`` must be unique within a scene."""

    kind: ClassVar[str] = ""
    name: str
    pose: Pose = field(default_factory=Pose)

    def dimensions(self) -> list[float]:
        """The MoveIt ``SolidPrimitive.dimensions`` of this shape."""
        raise NotImplementedError

    def coal_shape(self) -> coal.CollisionGeometry:
        """The Coal collision shape, centred on the pose."""
        raise NotImplementedError

    def _check_positive(self, **values: float) -> None:
        for key, value in values.items():
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise SceneError(
                    f"{self.kind} {self.name!r}: {key} must be a positive number of metres, "
                    f"got {value!r}"
                )


@dataclass(frozen=True)
class Box(Obstacle):
    """A box with side lengths ``size = (x, y, z)`` centred on its pose."""

    kind: ClassVar[str] = "box"
    size: tuple[float, float, float] = (0.1, 0.1, 0.1)

    def __post_init__(self) -> None:
        size = _finite_tuple(self.size, 3, f"box {self.name!r} size")
        object.__setattr__(self, "size", size)
        self._check_positive(x=size[0], y=size[1], z=size[2])

    def dimensions(self) -> list[float]:
        """``[x, y, z]``."""
        return list(self.size)

    def coal_shape(self) -> coal.CollisionGeometry:
        """``coal.Box`` (full side lengths)."""
        return coal.Box(*self.size)


@dataclass(frozen=True)
class Sphere(Obstacle):
    """A sphere of ``radius`` centred on its pose."""

    kind: ClassVar[str] = "sphere"
    radius: float = 0.05

    def __post_init__(self) -> None:
        self._check_positive(radius=self.radius)

    def dimensions(self) -> list[float]:
        """``[radius]``."""
        return [float(self.radius)]

    def coal_shape(self) -> coal.CollisionGeometry:
        """``coal.Sphere``."""
        return coal.Sphere(float(self.radius))


@dataclass(frozen=True)
class Cylinder(Obstacle):
    """A cylinder of ``radius`` and ``height`` centred on its pose, axis along the pose's z."""

    kind: ClassVar[str] = "cylinder"
    radius: float = 0.05
    height: float = 0.1

    def __post_init__(self) -> None:
        self._check_positive(radius=self.radius, height=self.height)

    def dimensions(self) -> list[float]:
        """MoveIt's order: ``[height, radius]``."""
        return [float(self.height), float(self.radius)]

    def coal_shape(self) -> coal.CollisionGeometry:
        """``coal.Cylinder(radius, height)``."""
        return coal.Cylinder(float(self.radius), float(self.height))


SHAPES: dict[str, type[Obstacle]] = {cls.kind: cls for cls in (Box, Sphere, Cylinder)}


@dataclass(frozen=True, eq=False)
class Mesh(Obstacle):
    """A triangle mesh placed by its pose: an OMPL.app world (``*_env.dae``), or any mesh.

    Attributes:
        path: the file it was read from ("" for a mesh given as arrays).
        vertices: (n, 3) float64 vertex positions in the mesh's own frame (the file's frame,
            as :func:`~sv_planning.robots.mesh.read_mesh` reads it); read-only.
        triangles: (m, 3) int32 vertex indices of each triangle; read-only.

    Equality is identity (the arrays are not compared). :meth:`coal_shape` builds the Coal
    BVH once and returns the same object after (Coal's collision queries leave it as it is).
    """

    kind: ClassVar[str] = "mesh"
    path: str = ""
    vertices: np.ndarray = field(default_factory=lambda: np.empty((0, 3)))
    triangles: np.ndarray = field(default_factory=lambda: np.empty((0, 3), dtype=np.int32))

    def __post_init__(self) -> None:
        where = f"mesh {self.name!r}" + (f" ({self.path})" if self.path else "")
        try:
            vertices = np.array(self.vertices, dtype=np.float64)
            triangles = np.array(self.triangles)
        except (TypeError, ValueError) as exc:
            raise SceneError(f"{where}: vertices and triangles must be numeric arrays") from exc
        if vertices.ndim != 2 or vertices.shape[1] != 3 or not len(vertices):
            raise SceneError(f"{where}: vertices must be a non-empty (n, 3) array, got shape "
                             f"{vertices.shape}")  # fmt: skip
        if not np.isfinite(vertices).all():
            raise SceneError(f"{where}: vertices must be finite")
        if triangles.ndim != 2 or triangles.shape[1] != 3 or not len(triangles):
            raise SceneError(f"{where}: triangles must be a non-empty (m, 3) array of vertex "
                             f"indices, got shape {triangles.shape}")  # fmt: skip
        if not np.issubdtype(triangles.dtype, np.integer) and not (
            np.issubdtype(triangles.dtype, np.floating) and (triangles == np.round(triangles)).all()
        ):
            raise SceneError(f"{where}: triangles must hold integer vertex indices")
        triangles = triangles.astype(np.int64)
        if triangles.min() < 0 or triangles.max() >= len(vertices):
            raise SceneError(f"{where}: triangles index vertices 0..{len(vertices) - 1}, got "
                             f"{triangles.min()}..{triangles.max()}")  # fmt: skip
        triangles = triangles.astype(np.int32)
        for arr in (vertices, triangles):
            arr.flags.writeable = False
        object.__setattr__(self, "path", str(self.path))
        object.__setattr__(self, "vertices", vertices)
        object.__setattr__(self, "triangles", triangles)
        object.__setattr__(self, "_shape", None)

    @classmethod
    def from_file(cls, name: str, path, pose: Pose | None = None, up: str = "z") -> Mesh:
        """The mesh of a file (Collada ``.dae``, …), by :func:`~sv_planning.robots.mesh.read_mesh`.

        ``up`` is read_mesh's frame: ``"z"`` the file's up axis to +Z, ``"y"`` OMPL.app's.

        Raises:
            SceneError: the file is missing or cannot be read as a mesh.
        """
        from pathlib import Path

        from ..errors import SVPlanningError
        from ..robots.mesh import read_mesh

        if not Path(path).is_file():
            raise SceneError(f"mesh {name!r}: file not found: {path}")
        try:
            mesh = read_mesh(path, up)
        except SVPlanningError as exc:
            raise SceneError(f"mesh {name!r}: {exc}") from exc
        return cls(name, pose if pose is not None else Pose(), path=str(path),
                   vertices=mesh.vertices, triangles=mesh.triangles)  # fmt: skip

    __eq__ = object.__eq__
    __hash__ = object.__hash__

    def __getstate__(self) -> dict:
        """The fields without the Coal BVH (rebuilt on the first :meth:`coal_shape`)."""
        return {**self.__dict__, "_shape": None}

    def dimensions(self) -> list[float]:
        """The side lengths of the box centred on the pose's origin that holds the mesh.

        A mesh is no MoveIt primitive: this is a size for callers that bound a scene.
        """
        return (2 * np.abs(self.vertices).max(axis=0)).tolist()

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The mesh's axis-aligned bounding box in its own frame: (lo (3,), hi (3,))."""
        return self.vertices.min(axis=0), self.vertices.max(axis=0)

    def coal_shape(self) -> coal.CollisionGeometry:
        """``coal.BVHModelOBBRSS`` of the triangles, built on the first call."""
        if self._shape is None:
            bvh = coal.BVHModelOBBRSS()
            bvh.beginModel(len(self.triangles), len(self.vertices))
            bvh.addVertices(self.vertices)
            bvh.addTriangles(self.triangles)
            bvh.endModel()
            object.__setattr__(self, "_shape", bvh)
        return self._shape


@dataclass(frozen=True)
class Scene:
    """A named set of obstacles (primitives, meshes) in the robot's base frame.

    Attributes:
        obstacles: the obstacles, with unique names.
        name: a label (a file name or a generator's name and seed).
        frame: the frame the poses are given in (informative; poses are taken as given in
            the robot's base frame).
    """

    obstacles: tuple[Obstacle, ...] = ()
    name: str = ""
    frame: str = "world"

    def __post_init__(self) -> None:
        obstacles = tuple(self.obstacles)
        for ob in obstacles:
            if not isinstance(ob, Obstacle):
                raise SceneError(
                    f"scene obstacles must be Box, Sphere, Cylinder or Mesh, got {ob!r}"
                )
        names = [ob.name for ob in obstacles]
        dupes = sorted({n for n in names if names.count(n) > 1})
        if dupes:
            raise SceneError(f"obstacle names must be unique, repeated: {', '.join(dupes)}")
        object.__setattr__(self, "obstacles", obstacles)

    def __len__(self) -> int:
        return len(self.obstacles)

    def __iter__(self):
        return iter(self.obstacles)


@dataclass(frozen=True, eq=False)
class PlanningProblem:
    """A scene, and a start and goal configuration of one robot.

    Attributes:
        scene: the obstacles.
        start: start configuration (dof,).
        goal: goal configuration (dof,).
        robot: the name of the robot the configurations belong to.
    """

    scene: Scene
    start: np.ndarray
    goal: np.ndarray
    robot: str = ""

    def __post_init__(self) -> None:
        for key in ("start", "goal"):
            arr = np.array(getattr(self, key), dtype=np.float64)
            arr.flags.writeable = False
            object.__setattr__(self, key, arr)


def make_obstacle(kind: str, name: str, dimensions: Sequence[float], pose: Pose) -> Obstacle:
    """Build a Box, Sphere or Cylinder from MoveIt's type name and ``dimensions`` list.

    Raises:
        SceneError: an unknown type, or dimensions of the wrong length or sign.
    """
    key = str(kind).lower()
    if key not in SHAPES:
        raise SceneError(
            f"obstacle {name!r}: unsupported primitive type {kind!r}; "
            f"expected one of {', '.join(SHAPES)}"
        )
    try:
        dims = [float(d) for d in dimensions]
    except (TypeError, ValueError) as exc:
        raise SceneError(
            f"obstacle {name!r}: dimensions must be numbers, got {dimensions!r}"
        ) from exc
    expected = {"box": 3, "sphere": 1, "cylinder": 2}[key]
    if len(dims) != expected:
        layout = {"box": "[x, y, z]", "sphere": "[radius]", "cylinder": "[height, radius]"}[key]
        raise SceneError(
            f"obstacle {name!r}: a {key} has dimensions {layout}, got {list(dimensions)!r}"
        )
    if key == "box":
        return Box(name, pose, size=tuple(dims))
    if key == "sphere":
        return Sphere(name, pose, radius=dims[0])
    return Cylinder(name, pose, radius=dims[1], height=dims[0])
