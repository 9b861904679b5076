"""MoveIt YAML as MotionBenchMaker writes it: PlanningScene and MotionPlanRequest.

A PlanningScene file holds ``world.collision_objects``, each with ``primitives`` (``type``:
``box`` [x, y, z], ``sphere`` [radius] or ``cylinder`` [height, radius]; the integer codes 1,
2, 3 of ``shape_msgs/SolidPrimitive`` are accepted too) and one ``primitive_poses`` entry per
primitive (``position`` {x, y, z}, ``orientation`` {x, y, z, w}; lists in that order are
accepted too). An object-level ``pose``, where present, is composed with each primitive pose.
Meshes and planes are not supported.

A MotionPlanRequest file holds ``start_state.joint_state`` (``name`` and ``position`` lists)
and ``goal_constraints[0].joint_constraints`` (``joint_name`` and ``position`` each). Joints
are matched by name; values for joints the robot locks (the Panda's fingers) are ignored.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pinocchio as pin
import yaml

from ..errors import ConfigurationError, RequestError, SceneError
from ..robots import Robot
from .scene import Pose, Scene, make_obstacle

#: ``shape_msgs/SolidPrimitive`` type codes.
PRIMITIVE_CODES = {1: "box", 2: "sphere", 3: "cylinder", 4: "cone"}


def _load_yaml(path: str | os.PathLike, error: type[Exception]) -> dict:
    path = Path(path)
    if not path.is_file():
        raise error(f"file not found: {path}")
    try:
        data = yaml.safe_load(path.read_text())
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        raise error(f"{path} is not valid YAML: {exc}") from exc
    if not isinstance(data, Mapping):
        raise error(f"{path} must hold a YAML mapping, got {type(data).__name__}")
    return dict(data)


def read_scene(path: str | os.PathLike) -> Scene:
    """Read a MoveIt PlanningScene YAML file.

    Raises:
        SceneError: a missing or malformed file, missing fields, unsupported shapes.
    """
    data = _load_yaml(path, SceneError)
    try:
        return scene_from_dict(data, name=Path(path).stem)
    except SceneError as exc:
        raise SceneError(f"{path}: {exc}") from None


def scene_from_dict(data: Mapping, name: str = "") -> Scene:
    """Build a :class:`Scene` from a parsed PlanningScene mapping (see :func:`read_scene`)."""
    world = data.get("world")
    if not isinstance(world, Mapping):
        raise SceneError("no 'world' section (expected world.collision_objects)")
    objects = world.get("collision_objects") or []
    if not isinstance(objects, list):
        raise SceneError("world.collision_objects must be a list")
    obstacles, frame = [], None
    for k, obj in enumerate(objects):
        if not isinstance(obj, Mapping):
            raise SceneError(f"world.collision_objects[{k}] must be a mapping")
        oid = str(obj.get("id") or f"object{k}")
        if obj.get("meshes") or obj.get("planes"):
            raise SceneError(
                f"object {oid!r}: meshes and planes are not supported, only primitives"
            )
        if frame is None:
            frame = (obj.get("header") or {}).get("frame_id")
        prims = obj.get("primitives") or []
        poses = obj.get("primitive_poses") or []
        if not isinstance(prims, list) or not isinstance(poses, list):
            raise SceneError(f"object {oid!r}: primitives and primitive_poses must be lists")
        if len(prims) != len(poses):
            raise SceneError(
                f"object {oid!r} has {len(prims)} primitives but {len(poses)} primitive_poses"
            )
        outer = _pose(obj["pose"], f"object {oid!r} pose") if obj.get("pose") else None
        for j, (prim, pose_data) in enumerate(zip(prims, poses)):
            where = f"object {oid!r} primitive {j}"
            if not isinstance(prim, Mapping):
                raise SceneError(f"{where} must be a mapping with 'type' and 'dimensions'")
            if "type" not in prim or "dimensions" not in prim:
                raise SceneError(f"{where} needs 'type' and 'dimensions'")
            kind = prim["type"]
            if isinstance(kind, int) and not isinstance(kind, bool):
                kind = PRIMITIVE_CODES.get(kind, kind)
            pose = _pose(pose_data, f"{where} pose")
            if outer is not None:
                pose = outer.compose(pose)
            dims = prim["dimensions"]
            if not isinstance(dims, (list, tuple)):
                raise SceneError(f"{where}: dimensions must be a list, got {dims!r}")
            label = oid if len(prims) == 1 else f"{oid}/{j}"
            obstacles.append(make_obstacle(kind, label, dims, pose))
    return Scene(tuple(obstacles), name=str(data.get("name") or name), frame=frame or "world")


def _xyz(value, keys: str, what: str) -> list:
    if isinstance(value, Mapping):
        missing = [k for k in keys if k not in value]
        if missing:
            raise SceneError(f"{what} is missing {', '.join(missing)}")
        return [value[k] for k in keys]
    if isinstance(value, (list, tuple)):
        if len(value) != len(keys):
            raise SceneError(f"{what} must have {len(keys)} values ({', '.join(keys)})")
        return list(value)
    raise SceneError(f"{what} must be a mapping {{{', '.join(keys)}}} or a list, got {value!r}")


def _pose(data, what: str) -> Pose:
    if not isinstance(data, Mapping):
        raise SceneError(f"{what} must be a mapping with position and orientation")
    if "position" not in data:
        raise SceneError(f"{what} has no position")
    position = _xyz(data["position"], "xyz", f"{what} position")
    orientation = _xyz(data.get("orientation", [0, 0, 0, 1]), "xyzw", f"{what} orientation")
    return Pose(tuple(position), tuple(orientation))


def scene_to_dict(scene: Scene) -> dict:
    """The PlanningScene mapping of ``scene`` (one collision object per obstacle)."""
    objects = []
    for ob in scene.obstacles:
        (px, py, pz), (qx, qy, qz, qw) = ob.pose.position, ob.pose.orientation
        objects.append(
            {
                "header": {"frame_id": scene.frame},
                "id": ob.name,
                "primitives": [{"type": ob.kind, "dimensions": ob.dimensions()}],
                "primitive_poses": [
                    {
                        "position": {"x": px, "y": py, "z": pz},
                        "orientation": {"x": qx, "y": qy, "z": qz, "w": qw},
                    }
                ],
            }
        )
    return {"name": scene.name, "world": {"collision_objects": objects}, "is_diff": True}


def write_scene(scene: Scene, path: str | os.PathLike) -> Path:
    """Write ``scene`` as a PlanningScene YAML file that :func:`read_scene` reads back."""
    path = Path(path)
    path.write_text(yaml.safe_dump(scene_to_dict(scene), sort_keys=False))
    return path


@functools.cache
def _urdf_joint_names(source: str) -> tuple[str, ...]:
    try:
        model = pin.buildModelFromUrdf(source)
    except (RuntimeError, ValueError, OSError):
        return ()
    return tuple(model.names[j] for j in range(1, model.njoints))


def locked_joint_names(robot: Robot) -> tuple[str, ...]:
    """Joints of the robot's URDF that the robot locks (e.g. the Panda's fingers)."""
    source = robot.source
    if not source or not Path(source).is_file():
        return ()
    return tuple(n for n in _urdf_joint_names(source) if n not in robot.joint_names)


def read_request(path: str | os.PathLike, robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """Read a MotionPlanRequest YAML file: the start and goal configurations of ``robot``.

    Returns:
        ``(start, goal)``, each (dof,) in the order of ``robot.joint_names``.

    Raises:
        RequestError: a missing or malformed file, missing fields, unknown or missing joints.
        ConfigurationError: values more than ``CLAMP_TOLERANCE`` (1e-3) outside the
            robot's bounds; values within it are moved onto the limit with a
            :class:`~sv_planning.robots.robot.BoundsWarning` naming the joint.
    """
    data = _load_yaml(path, RequestError)
    try:
        return request_from_dict(data, robot)
    except RequestError as exc:
        raise RequestError(f"{path}: {exc}") from None


def request_from_dict(data: Mapping, robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """Start and goal from a parsed MotionPlanRequest mapping (see :func:`read_request`)."""
    state = (data.get("start_state") or {}).get("joint_state")
    if not isinstance(state, Mapping):
        raise RequestError("no start_state.joint_state")
    names, positions = state.get("name"), state.get("position")
    if not isinstance(names, list) or not isinstance(positions, list):
        raise RequestError("start_state.joint_state needs 'name' and 'position' lists")
    if len(names) != len(positions):
        raise RequestError(
            f"start_state.joint_state has {len(names)} names but {len(positions)} positions"
        )
    start = _match(robot, zip(names, positions), "start_state.joint_state")

    goals = data.get("goal_constraints")
    if not isinstance(goals, list) or not goals:
        raise RequestError("no goal_constraints (expected a list with joint_constraints)")
    constraints = goals[0].get("joint_constraints") if isinstance(goals[0], Mapping) else None
    if not isinstance(constraints, list) or not constraints:
        raise RequestError("goal_constraints[0] has no joint_constraints")
    pairs = []
    for k, c in enumerate(constraints):
        if not isinstance(c, Mapping) or "joint_name" not in c or "position" not in c:
            raise RequestError(
                f"goal_constraints[0].joint_constraints[{k}] needs joint_name and position"
            )
        pairs.append((c["joint_name"], c["position"]))
    goal = _match(robot, pairs, "goal_constraints[0].joint_constraints")
    # a value up to CLAMP_TOLERANCE outside a limit is moved onto it, with a warning
    return robot.clamp_configuration(start, "start"), robot.clamp_configuration(goal, "goal")


def _match(robot: Robot, pairs, what: str) -> np.ndarray:
    index = {n: i for i, n in enumerate(robot.joint_names)}
    locked = set(locked_joint_names(robot))
    out = np.full(robot.dof, np.nan)
    for name, value in pairs:
        name = str(name)
        if name in locked:
            continue
        if name not in index:
            raise RequestError(
                f"{what}: unknown joint {name!r} for {robot.name}; "
                f"expected {', '.join(robot.joint_names)}"
            )
        try:
            out[index[name]] = float(value)
        except (TypeError, ValueError) as exc:
            raise RequestError(f"{what}: {name} = {value!r} is not a number") from exc
    missing = [robot.joint_names[i] for i in np.flatnonzero(np.isnan(out))]
    if missing:
        raise RequestError(f"{what} has no value for {', '.join(missing)}")
    if not np.isfinite(out).all():
        bad = robot.joint_names[int(np.flatnonzero(~np.isfinite(out))[0])]
        raise ConfigurationError(f"{what}: {bad} is not finite")
    return out


def request_to_dict(robot: Robot, start, goal, group: str = "") -> dict:
    """A MotionPlanRequest mapping for ``start`` and ``goal`` of ``robot``."""
    start = robot.check_configurations(start, "start")[0]
    goal = robot.check_configurations(goal, "goal")[0]
    return {
        "group_name": group or robot.name,
        "start_state": {
            "joint_state": {"name": list(robot.joint_names), "position": start.tolist()}
        },
        "goal_constraints": [
            {
                "joint_constraints": [
                    {
                        "joint_name": n,
                        "position": float(v),
                        "tolerance_above": 0.001,
                        "tolerance_below": 0.001,
                        "weight": 1.0,
                    }
                    for n, v in zip(robot.joint_names, goal)
                ]
            }
        ],
    }


def write_request(robot: Robot, start, goal, path: str | os.PathLike, group: str = "") -> Path:
    """Write a MotionPlanRequest YAML file that :func:`read_request` reads back."""
    path = Path(path)
    path.write_text(yaml.safe_dump(request_to_dict(robot, start, goal, group), sort_keys=False))
    return path
