"""The two pages: the swept volume of one motion, and planned paths in a scene."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..planning.scene import Scene
from ..robots.robot import Robot
from ..sweep import SweptVolumeLabeler, default_resolution
from .drawing import (
    MESH_DETAIL,
    Clips,
    RobotDrawing,
    draw_cells,
    draw_scene,
    frame_camera,
    geometry_box,
    scene_box,
)
from .page import Page, VizError
from .surface import check_cells

#: Colours of the paths of a page, in the order given (0xRRGGBB).
PATH_COLORS = (0x1F77B4, 0xFF7F0E, 0x2CA02C, 0xD62728, 0x9467BD)
SV_COLOR = 0x3A7BD5


def _labeler(robot: Robot, resolution: float | None, steps: int) -> SweptVolumeLabeler:
    return SweptVolumeLabeler(robot, resolution=resolution, steps=steps)


def _is_mesh_body(robot: Robot) -> bool:
    return robot.spec is not None and robot.spec.is_mesh


def _one(robot: Robot, q, what: str) -> np.ndarray:
    arr = robot.check_configurations(q, what)
    if len(arr) != 1:
        raise VizError(f"{what} must be one configuration ({robot.dof},), got shape {arr.shape}")
    return arr[0]


def sweep_page(
    robot: Robot,
    q1,
    q2,
    cells=None,
    *,
    resolution: float | None = None,
    steps: int = 100,
    between: int = 3,
    title: str | None = None,
    detail: float = MESH_DETAIL,
) -> Page:
    """A page of one straight C-space motion and its swept volume.

    The robot at the start and the end, ``between`` faint poses on the way, and the
    occupied cubes of the motion drawn as one surface (their boundary faces); the
    title gives the volume and the cube count.

    Args:
        robot: the robot.
        q1: start configuration (dof,).
        q2: end configuration (dof,).
        cells: the motion's occupied cubes (m, 3), as
            ``SweptVolumeLabeler(robot, resolution, steps).cells(q1, q2)`` gives them;
            computed so when omitted.
        resolution: Δ, the cube side of ``cells`` in metres.
        steps: N, the labeler's interpolation steps, when ``cells`` is omitted.
        between: poses drawn between the start and the end.
        title: the page's title (default: robot, volume, cube count).
        detail: the robot's mesh vertices closer than this (metres) are merged.

    Raises:
        ConfigurationError: a configuration of the wrong shape or out of bounds.
        LabelerSettingsError: a bad resolution or steps.
        CellsError: ``cells`` is not an (m, 3) array of integers.
        VizError: a robot that is not a ``Robot``, a negative ``between``, meshcat missing.
    """
    if not isinstance(robot, Robot):
        raise VizError(f"robot must be a Robot (see load_robot), got {robot!r}")
    a = _one(robot, q1, "q1")
    b = _one(robot, q2, "q2")
    if resolution is None:
        resolution = default_resolution(robot)
    if isinstance(between, bool) or not isinstance(between, (int, np.integer)) or between < 0:
        raise VizError(f"between must be a whole number of poses >= 0, got {between!r}")
    if cells is None:
        labeler = _labeler(robot, resolution, steps)
        resolution = labeler.resolution
        cells = labeler.cells(a, b)
    else:
        _labeler(robot, resolution, 1)  # the labeler's checks of the resolution
    cells = check_cells(cells)
    volume = len(cells) * float(resolution) ** 3
    if title is None:
        title = (
            f"{robot.name}: swept volume {volume:.4g} mesh units³, {len(cells)} cubes of "
            f"side {float(resolution):g}"
            if _is_mesh_body(robot)
            else f"{robot.name}: swept volume {volume:.4g} m³, {len(cells)} cubes of "
            f"{float(resolution) * 100:g} cm"
        )
    page = Page(
        title,
        legend=[
            f"start (light) → end (dark), {between} poses between; the swept volume is "
            "the surface of the occupied cubes (toggle it under Scene ▸ meshcat)",
        ],
    )
    t = np.arange(1, between + 1) / (between + 1)
    poses = [("start", a, 0xE6E6E6, 1.0), ("end", b, 0x5A5A5A, 1.0)]
    poses += [(f"between_{k + 1}", (1 - s) * a + s * b, 0xB0B0B0, 0.3) for k, s in enumerate(t)]
    for node, q, color, opacity in poses:
        RobotDrawing(page, robot, node, color=color, opacity=opacity, detail=detail).pose(q)
    faces = draw_cells(page, cells, float(resolution), "swept_volume", SV_COLOR, opacity=0.4)
    page.info = {"cells": len(cells), "volume": volume, "faces": faces}
    if len(cells):
        lo = cells.min(axis=0) * float(resolution)
        hi = (cells.max(axis=0) + 1) * float(resolution)
    else:
        lo, hi = geometry_box(robot, np.stack([a, b]))
    frame_camera(page, lo, hi)
    return page


def _frames(waypoints: np.ndarray, count: int) -> tuple[np.ndarray, np.ndarray]:
    """Configurations along a polyline, and each one's fraction of its C-space length.

    ``count`` evenly spaced along the length, plus every waypoint.
    """
    steps = np.linalg.norm(np.diff(waypoints, axis=0), axis=1)
    total = float(steps.sum())
    if len(waypoints) == 1 or total == 0:
        return waypoints[:1], np.zeros(1)
    at = np.concatenate([[0.0], np.cumsum(steps)]) / total
    s = np.union1d(np.linspace(0, 1, count), at)
    q = np.stack([np.interp(s, at, waypoints[:, i]) for i in range(waypoints.shape[1])], 1)
    return q, s


def path_cells(labeler: SweptVolumeLabeler, waypoints) -> np.ndarray:
    """The occupied cubes of a path: the union of each segment's straight-line sweep."""
    waypoints = labeler.robot.check_configurations(waypoints, "waypoints")
    if len(waypoints) == 1:
        return labeler.cells(waypoints[0])
    parts = [labeler.cells(a, b) for a, b in zip(waypoints[:-1], waypoints[1:])]
    return np.unique(np.concatenate(parts), axis=0)


def path_page(
    robot: Robot,
    scene: Scene,
    paths: Mapping[str, np.ndarray],
    *,
    cells: Mapping[str, np.ndarray] | None = None,
    swept_volumes: bool = True,
    resolution: float | None = None,
    steps: int = 100,
    duration: float = 5.0,
    fps: int = 15,
    title: str | None = None,
    detail: float = MESH_DETAIL,
) -> Page:
    """A page of a scene and planned paths: each path's robot animated, its SV a toggle.

    The scene's obstacles; for each path, a robot that moves along it (play, pause and
    scrub under Animations ▸ default; all paths take ``duration`` seconds) and the
    swept volume of the path (the union of its segments' cubes, under Scene ▸ meshcat ▸
    ``<name>``).

    Args:
        robot: the robot.
        scene: the obstacles.
        paths: waypoints (n, dof) by name, e.g. ``{"SV′": sv_path, "Euclidean": path}``.
        cells: each path's occupied cubes by name, as :func:`path_cells` gives them;
            computed so for the paths without.
        swept_volumes: draw the paths' swept volumes.
        resolution: Δ of the swept volumes in metres.
        steps: N, the labeler's interpolation steps per segment.
        duration: seconds each path's animation takes.
        fps: keyframes per second of the animation, besides one at each waypoint; the
            viewer interpolates each geometry's placement between them.
        title: the page's title (default: robot, scene, each path's swept volume).
        detail: the robot's mesh vertices closer than this (metres) are merged.

    Raises:
        ConfigurationError: waypoints of the wrong shape or out of bounds.
        VizError: no paths, a name that is empty, a bad duration or fps, meshcat missing.
    """
    if not isinstance(robot, Robot):
        raise VizError(f"robot must be a Robot (see load_robot), got {robot!r}")
    if not isinstance(scene, Scene):
        raise VizError(f"scene must be a Scene (see read_scene, generate_problem), got {scene!r}")
    if not isinstance(paths, Mapping) or not paths:
        raise VizError(f"paths must be a non-empty mapping of name to waypoints, got {paths!r}")
    if not (isinstance(duration, (int, float)) and np.isfinite(duration) and duration > 0):
        raise VizError(f"duration must be a positive number of seconds, got {duration!r}")
    if isinstance(fps, bool) or not isinstance(fps, (int, np.integer)) or fps < 1:
        raise VizError(f"fps must be a whole number of keyframes per second >= 1, got {fps!r}")
    cells = dict(cells or {})
    unknown = sorted(set(cells) - set(paths))
    if unknown:
        raise VizError(f"cells given for {unknown}, which are not among the paths {list(paths)}")
    names = {}
    for name in paths:
        node = str(name).replace("/", "_").strip()
        if not node or node == "scene" or node in names.values():
            raise VizError(f"path name {name!r}: names must be non-empty, distinct and not 'scene'")
        names[name] = node
    waypoints = {
        name: robot.check_configurations(q, f"paths[{name!r}]") for name, q in paths.items()
    }
    for name, q in waypoints.items():
        if len(q) == 0:
            raise VizError(f"paths[{name!r}] has no waypoints (no solution to draw?)")
    labeler = None
    volumes = {}
    if resolution is None:
        resolution = default_resolution(robot)
    if swept_volumes:
        for name in paths:
            if name not in cells:
                labeler = labeler or _labeler(robot, resolution, steps)
                cells[name] = path_cells(labeler, waypoints[name])
            cells[name] = check_cells(cells[name])
            volumes[name] = len(cells[name]) * float(resolution) ** 3
    label = scene.name or "scene"
    if title is None:
        unit = "mesh units³" if _is_mesh_body(robot) else "m³"
        parts = [f"{name} {volumes[name]:.3g} {unit}" for name in paths] if volumes else []
        title = f"{robot.name} in {label}" + (": swept volume " + ", ".join(parts) if parts else "")
    legend = []
    for k, (name, q) in enumerate(waypoints.items()):
        colour = _colour_name(PATH_COLORS[k % len(PATH_COLORS)])
        line = f"{name} ({colour}): {len(q)} waypoints"
        if name in volumes:
            line += f", {len(cells[name])} cubes"
        legend.append(line)
    legend.append("play, pause, scrub: Animations ▸ default; swept volumes: Scene ▸ meshcat")
    page = Page(title, legend)
    obstacles = draw_scene(page, scene) if len(scene) else []
    animation = Clips()
    boxes = [scene_box(scene)] if len(scene) else []
    info = {"obstacles": obstacles, "paths": {}}
    for k, (name, q) in enumerate(waypoints.items()):
        node = names[name]
        colour = PATH_COLORS[k % len(PATH_COLORS)]
        drawing = RobotDrawing(page, robot, f"{node}/robot", color=_lighter(colour), detail=detail)
        configurations, s = _frames(q, int(round(duration * fps)) + 1)
        drawing.pose(configurations[0])
        animation.clips += drawing.clips(configurations, s * duration)
        faces = 0
        if swept_volumes:
            faces = draw_cells(page, cells[name], float(resolution), f"{node}/swept_volume", colour)
            if len(cells[name]):
                boxes.append(
                    (
                        cells[name].min(axis=0) * float(resolution),
                        (cells[name].max(axis=0) + 1) * float(resolution),
                    )
                )
        boxes.append(geometry_box(robot, q))
        info["paths"][name] = {
            "node": node,
            "waypoints": len(q),
            "cells": len(cells[name]) if swept_volumes else None,
            "faces": faces,
        }
    page.viewer.set_animation(animation, play=True, repetitions=1000)
    lo = np.min([b[0] for b in boxes], axis=0)
    hi = np.max([b[1] for b in boxes], axis=0)
    frame_camera(page, lo, hi, _view_direction(scene))
    page.info = info
    return page


def _view_direction(scene: Scene) -> np.ndarray:
    """From behind the robot's base, looking at the obstacles, a little from the side."""
    default = np.array([1.0, 0.9, 0.7])
    if not len(scene):
        return default
    lo, hi = scene_box(scene)
    away = -(lo + hi)[:2] / 2  # from the obstacles towards the base, horizontally
    if np.linalg.norm(away) < 0.1:
        return default
    away /= np.linalg.norm(away)
    side = np.array([-away[1], away[0]])
    return np.array([*(away + 0.8 * side), 1.0])


def _lighter(color: int, amount: float = 0.45) -> int:
    rgb = np.array([(color >> 16) & 255, (color >> 8) & 255, color & 255], dtype=float)
    r, g, b = (rgb + (255 - rgb) * amount).round().astype(int)
    return int(r) << 16 | int(g) << 8 | int(b)


def _colour_name(color: int) -> str:
    return {0x1F77B4: "blue", 0xFF7F0E: "orange", 0x2CA02C: "green", 0xD62728: "red"}.get(
        color, "purple"
    )
