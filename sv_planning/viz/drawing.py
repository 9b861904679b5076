"""Drawing a `Robot`, a `Scene` and a cube set into a :class:`~.page.Page`.

Robots and obstacles go through Pinocchio's ``MeshcatVisualizer``: it turns Coal's shapes
into meshcat geometry and a configuration into the placement of every geometry. One
thing is ours: a mesh file is drawn from the triangles Pinocchio already loaded, with
its vertices merged on a grid of ``detail`` metres, instead of embedding the file (the
Panda's visual meshes are 11 MB of COLLADA text, a page per robot drawn).
"""

from __future__ import annotations

import warnings
import weakref
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin

from .._warn import warn
from ..planning.scene import Scene
from ..robots.kinematics import compose
from ..robots.robot import Robot
from .page import Page, VizError
from .surface import cube_surface

#: Vertices of a robot's meshes closer than this (metres) are merged into one.
MESH_DETAIL = 0.006

_VISUALS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_MESHES: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}


def visual_model(robot: Robot) -> tuple[pin.GeometryModel, str]:
    """The geometry a robot is drawn with, and which it is: ``"visual"`` or ``"collision"``.

    The URDF's visual elements where it has them (the Panda's meshes from
    example-robot-data), its collision geometry otherwise (the L-shape's boxes, and a
    URDF without visual elements). Kept per robot, as the Panda's meshes take a second
    or two to load.
    """
    if not isinstance(robot, Robot):
        raise VizError(f"robot must be a Robot (see load_robot), got {robot!r}")
    if robot in _VISUALS:
        return _VISUALS[robot]
    result = (robot.collision_model, "collision")
    urdf = Path(robot.source) if robot.source != "built-in" else None
    if urdf is not None and urdf.is_file():
        from ..robots import example_robot_data_share

        dirs = [str(d) for d in (robot.spec.package_dirs if robot.spec else ())]
        dirs += [str(example_robot_data_share()), str(urdf.parent)]
        try:
            # the reduced model keeps the links of locked joints as frames: their visuals
            # hang there, placed at the locked value
            visual = pin.buildGeomFromUrdf(robot.model, str(urdf), pin.VISUAL, package_dirs=dirs)
        except (RuntimeError, ValueError, OSError) as exc:
            warn(
                f"{robot.name}: drawing its collision geometry, as its visual geometry "
                f"cannot be loaded from {urdf}: {exc}"
            )
        else:
            if visual.ngeoms:
                result = (visual, "visual")
    _VISUALS[robot] = result
    return result


def _triangles(mesh) -> tuple[np.ndarray, np.ndarray]:
    vertices = np.array(mesh.vertices(), dtype=np.float64).reshape(-1, 3)
    faces = np.empty((mesh.num_tris, 3), dtype=np.int64)
    for k in range(mesh.num_tris):
        tri = mesh.tri_indices(k)
        faces[k] = (tri[0], tri[1], tri[2])
    return vertices, faces


def simplify(vertices, faces, detail: float) -> tuple[np.ndarray, np.ndarray]:
    """Merge the vertices of a triangle mesh that share a cube of side ``detail``.

    Vertex clustering: each vertex moves to the mean of its cube's vertices; triangles
    that collapse, and repeats, are dropped.

    Returns:
        ``(vertices, faces)`` of the simpler mesh, float64 (V, 3) and int64 (T, 3).
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    if len(faces) == 0 or detail <= 0:
        return vertices, faces
    key = np.floor(vertices / detail).astype(np.int64)
    _, cluster = np.unique(key, axis=0, return_inverse=True)
    cluster = cluster.reshape(-1)
    count = np.bincount(cluster)
    merged = np.stack([np.bincount(cluster, vertices[:, i]) for i in range(3)], axis=1)
    merged /= count[:, None]
    f = cluster[faces]
    keep = (f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])
    f = f[keep]
    _, first = np.unique(np.sort(f, axis=1), axis=0, return_index=True)
    f = f[np.sort(first)]
    used, index = np.unique(f, return_inverse=True)
    return merged[used], index.reshape(-1, 3)


def _mesh_geometry(geometry_object, detail: float):
    import meshcat.geometry as mg

    scale = np.array(geometry_object.meshScale, dtype=np.float64).reshape(3)
    key = (geometry_object.meshPath, tuple(scale), float(detail))
    if key not in _MESHES:
        vertices, faces = _triangles(geometry_object.geometry)
        # Pinocchio loaded the mesh scaled, and the visualizer scales its placement too
        vertices = vertices / np.where(scale == 0, 1.0, scale)
        _MESHES[key] = simplify(vertices, faces, detail / max(float(np.abs(scale).max()), 1e-12))
    vertices, faces = _MESHES[key]
    return mg.TriangularMeshGeometry(vertices, faces)


def _visualizer(model, geometry, detail: float):
    from pinocchio.visualize import MeshcatVisualizer

    class _Visualizer(MeshcatVisualizer):
        def loadMeshFromFile(self, geometry_object):  # noqa: N802 - Pinocchio's name
            if not hasattr(geometry_object.geometry, "num_tris"):
                return super().loadMeshFromFile(geometry_object)
            return _mesh_geometry(geometry_object, detail)

    return _Visualizer(model, None, geometry)


def _rgba(color: int, opacity: float) -> list[float]:
    return [((color >> 16) & 255) / 255, ((color >> 8) & 255) / 255, (color & 255) / 255, opacity]


def _node(name: str) -> str:
    text = str(name).replace("/", "_").strip()
    if not text:
        raise VizError(f"a name in a page must be a non-empty text, got {name!r}")
    return text


class RobotDrawing:
    """One copy of a robot in a page, to pose or animate.

    Args:
        page: the page to draw into.
        robot: the robot.
        node: its folder in the page's scene tree (``/meshcat/<node>/visuals/...``).
        color: RGB as an int (0xRRGGBB) for all its geometry.
        opacity: 1 opaque, less for a ghost.
        detail: vertices of its meshes closer than this are merged (metres).
    """

    def __init__(
        self,
        page: Page,
        robot: Robot,
        node: str,
        color: int = 0xD0D0D0,
        opacity: float = 1.0,
        detail: float = MESH_DETAIL,
    ):
        self.robot = robot
        geometry, self.geometry_kind = visual_model(robot)
        self._viz = _visualizer(robot.model, geometry, detail)
        self._viz.initViewer(viewer=page.viewer)
        with warnings.catch_warnings():
            warnings.simplefilter("error", UserWarning)  # a geometry meshcat cannot draw
            try:
                self._viz.loadViewerModel(rootNodeName=node, visual_color=_rgba(color, opacity))
            except UserWarning as exc:
                raise VizError(f"{robot.name}: cannot draw its geometry: {exc}") from exc
        self.node = node
        self.geometry_names = [g.name for g in geometry.geometryObjects]
        objects = geometry.geometryObjects
        self._mounts = (
            np.array([g.parentJoint for g in objects], dtype=np.intp),
            np.array([np.array(g.placement.rotation) for g in objects]).reshape(-1, 3, 3),
            np.array([np.array(g.placement.translation) for g in objects]).reshape(-1, 3),
        )

    def pose(self, q) -> None:
        """Place the robot at configuration ``q`` (dof,)."""
        q = self.robot.check_configurations(q)[0]
        self._viz.display(self.robot.to_pinocchio(q))

    def clips(self, configurations, times) -> list[dict]:
        """Keyframes of every geometry: ``configurations[i]`` (n, dof) at ``times[i]`` (s).

        Returns the clips of a meshcat ``set_animation`` command, one per geometry, each
        with a position and a quaternion track as float32 arrays (three.js reads them as
        they are). The placements come from the robot's batched kinematics, all frames at
        once; the geometry's scale stays what :meth:`pose` set.
        """
        from scipy.spatial.transform import Rotation
        from umsgpack import Ext

        q = self.robot.check_configurations(configurations, "configurations")
        times = np.asarray(times, dtype=np.float32)
        rot, pos = self.robot.joint_placements(q)
        joint, mount_rot, mount_pos = self._mounts
        r, p = compose(rot[:, joint], pos[:, joint], mount_rot, mount_pos)  # (n, G, ...)
        xyzw = Rotation.from_matrix(r.reshape(-1, 3, 3)).as_quat().reshape(len(q), -1, 4)

        def f32(a) -> Ext:
            return Ext(0x17, np.ascontiguousarray(a, dtype="<f4").tobytes())  # Float32Array

        return [
            {
                "path": f"/meshcat/{self.node}/visuals/{name}",
                "clip": {
                    "fps": 1.0,  # times in seconds
                    "name": "default",
                    "tracks": [
                        {"name": ".position", "type": "vector3", "times": f32(times),
                         "values": f32(p[:, g])},
                        {"name": ".quaternion", "type": "quaternion", "times": f32(times),
                         "values": f32(xyzw[:, g])},
                    ],
                },
            }
            for g, name in enumerate(self.geometry_names)
        ]  # fmt: skip


class Clips:
    """The argument of ``meshcat.Visualizer.set_animation``: clips already lowered."""

    def __init__(self, clips: Sequence[dict] = ()):
        self.clips = list(clips)

    def lower(self) -> list[dict]:
        """The clips, as meshcat's ``Animation.lower`` gives them."""
        return self.clips


def draw_scene(page: Page, scene: Scene, node: str = "scene", color: int = 0x8C9BAA) -> list[str]:
    """Draw every obstacle of ``scene``; returns their paths in the page."""
    if not isinstance(scene, Scene):
        raise VizError(f"scene must be a Scene (see read_scene, generate_problem), got {scene!r}")
    geometry = pin.GeometryModel()
    for ob in scene:
        geometry.addGeometryObject(
            pin.GeometryObject(_node(ob.name), 0, 0, ob.pose.se3(), ob.coal_shape())
        )
    model = pin.Model()
    viz = _visualizer(model, geometry, MESH_DETAIL)
    viz.initViewer(viewer=page.viewer)
    viz.loadViewerModel(rootNodeName=node, visual_color=_rgba(color, 1.0))
    viz.display(pin.neutral(model))
    return [f"/meshcat/{node}/visuals/{g.name}" for g in geometry.geometryObjects]


def draw_cells(
    page: Page, cells, resolution: float, node: str, color: int, opacity: float = 0.35
) -> int:
    """Draw the boundary of a cube set as one mesh at ``/meshcat/<node>``; returns its faces."""
    import meshcat.geometry as mg

    vertices, triangles = cube_surface(cells, resolution)
    if len(triangles):
        material = mg.MeshLambertMaterial(
            color=color, opacity=opacity, transparent=opacity < 1, depthWrite=opacity >= 1
        )
        page.viewer[node].set_object(mg.TriangularMeshGeometry(vertices, triangles), material)
    return len(triangles) // 2


def frame_camera(page: Page, lo, hi, direction=(1.0, 0.9, 0.7)) -> None:
    """Look at the box ``[lo, hi]`` from ``direction``, far enough to see it whole.

    meshcat's orbit controls turn about the world origin whatever the camera's parent
    transform, so the page's content (with the grid and the axes) is shifted to put the
    box's centre there, and the camera orbits the content.
    """
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    centre = (lo + hi) / 2
    radius = max(float(np.linalg.norm(hi - lo)) / 2, 0.2)
    d = np.asarray(direction, dtype=float)
    # a sphere of the box's radius fills the 75° view at radius / sin(37.5°)
    offset = d / np.linalg.norm(d) * radius / np.sin(np.radians(75 / 2)) * 0.8
    shift = np.eye(4)
    shift[:3, 3] = -centre
    for node in ("/meshcat", "/Grid", "/Axes"):
        page.viewer[node].set_transform(shift)
    # the camera sits in three.js's y-up frame: world (x, y, z) is (x, z, -y) there
    page.viewer["/Cameras/default/rotated/<object>"].set_property(
        "position", [float(offset[0]), float(offset[2]), float(-offset[1])]
    )


def geometry_box(robot: Robot, configurations, margin: float = 0.15):
    """A box around the robot's geometry origins over ``configurations`` (n, dof), widened."""
    place = robot.geometry_placements(np.atleast_2d(configurations))[..., 3]  # (n, G, 3)
    points = place.reshape(-1, 3)
    return points.min(axis=0) - margin, points.max(axis=0) + margin


def scene_box(scene: Scene):
    """A box around the obstacles of ``scene`` (their centres widened by their size)."""
    lo, hi = [], []
    for ob in scene:
        half = 0.5 * float(np.linalg.norm(ob.dimensions()))
        centre = np.array(ob.pose.position)
        lo.append(centre - half)
        hi.append(centre + half)
    return np.min(lo, axis=0), np.max(hi, axis=0)
