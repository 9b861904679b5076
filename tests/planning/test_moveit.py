from pathlib import Path

import numpy as np
import pytest

import sv_planning as sv
from sv_planning.errors import ConfigurationError, RequestError, SceneError
from sv_planning.planning import (
    Box,
    Cylinder,
    Pose,
    Scene,
    Sphere,
    read_request,
    read_scene,
    write_request,
    write_scene,
)
from sv_planning.planning.moveit import locked_joint_names, request_from_dict, scene_from_dict

DATA = Path(sv.__file__).parent / "planning" / "data"


def _scene_yaml(objects):
    return {"world": {"collision_objects": objects}}


def _object(kind="box", dims=(0.1, 0.2, 0.3), position=None, orientation=None, **extra):
    pose = {"position": position or {"x": 0.5, "y": 0.0, "z": 0.2}}
    if orientation is not None:
        pose["orientation"] = orientation
    return {
        "id": "thing",
        "primitives": [{"type": kind, "dimensions": list(dims)}],
        "primitive_poses": [pose],
        **extra,
    }


def test_round_trip(tmp_path):
    scene = Scene(
        (
            Box("b", Pose((0.5, 0.1, 0.2), (0, 0, np.sin(0.3), np.cos(0.3))), size=(0.1, 0.2, 0.3)),
            Sphere("s", Pose((0.4, -0.2, 0.5)), radius=0.07),
            Cylinder("c", Pose((0.3, 0.3, 0.1)), radius=0.04, height=0.25),
        ),
        name="mixed",
    )
    back = read_scene(write_scene(scene, tmp_path / "s.yaml"))
    assert [o.name for o in back] == ["b", "s", "c"]
    assert back.obstacles[0].size == pytest.approx((0.1, 0.2, 0.3))
    assert back.obstacles[0].pose.orientation == pytest.approx(scene.obstacles[0].pose.orientation)
    assert back.obstacles[2].radius == pytest.approx(0.04) and back.obstacles[2].height == 0.25


def test_moveit_conventions():
    # cylinder dimensions are [height, radius]; integer type codes; list quaternions
    cyl = scene_from_dict(_scene_yaml([_object("cylinder", (0.3, 0.05))])).obstacles[0]
    assert (cyl.height, cyl.radius) == (0.3, 0.05)
    sph = scene_from_dict(_scene_yaml([_object(2, (0.1,))])).obstacles[0]
    assert isinstance(sph, Sphere)
    turned = _object(orientation=[0, 0, 1, 1], position=[1, 2, 3])
    ob = scene_from_dict(_scene_yaml([turned])).obstacles[0]
    assert ob.pose.position == (1, 2, 3)
    assert ob.pose.rotation() @ np.array([1.0, 0, 0]) == pytest.approx([0, 1, 0])


def test_object_pose_composes_with_primitive_pose():
    obj = _object(position={"x": 0.1, "y": 0, "z": 0})
    obj["pose"] = {
        "position": {"x": 1, "y": 0, "z": 0},
        "orientation": {"x": 0, "y": 0, "z": 1, "w": 0},
    }
    ob = scene_from_dict(_scene_yaml([obj])).obstacles[0]
    assert ob.pose.position == pytest.approx((0.9, 0, 0))


@pytest.mark.parametrize(
    "objects, match",
    [
        ([_object("cone", (0.1, 0.1))], "unsupported primitive type 'cone'"),
        ([_object("box", (0.1, 0.2))], r"box has dimensions \[x, y, z\]"),
        ([_object("sphere", (-0.1,))], "radius must be a positive"),
        ([_object(meshes=[{"vertices": []}])], "meshes and planes are not supported"),
        ([{**_object(), "primitive_poses": []}], "1 primitives but 0 primitive_poses"),
        ([_object(position={"x": 1, "y": 2})], "position is missing z"),
        ([_object(orientation=[0, 0, 0, 0])], "norm is zero"),
    ],
)
def test_bad_objects(objects, match):
    with pytest.raises(SceneError, match=match):
        scene_from_dict(_scene_yaml(objects))


def test_bad_files(tmp_path):
    with pytest.raises(SceneError, match="file not found"):
        read_scene(tmp_path / "none.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("world: [unclosed")
    with pytest.raises(SceneError, match="not valid YAML"):
        read_scene(bad)
    bad.write_text("- just a list")
    with pytest.raises(SceneError, match="YAML mapping"):
        read_scene(bad)
    bad.write_text("name: x\n")
    with pytest.raises(SceneError, match="no 'world' section"):
        read_scene(bad)
    dup = _scene_yaml([_object(), _object()])
    with pytest.raises(SceneError, match="repeated: thing"):
        scene_from_dict(dup)


def test_shipped_samples(panda, lshape):
    for robot, name in ((panda, "panda_table"), (lshape, "lshape_window")):
        scene = read_scene(DATA / f"{name}_scene.yaml")
        start, goal = read_request(DATA / f"{name}_request.yaml", robot)
        assert len(scene) >= 4 and start.shape == goal.shape == (robot.dof,)


def test_request_matches_names_and_ignores_fingers(panda, tmp_path):
    assert set(locked_joint_names(panda)) == {"panda_finger_joint1", "panda_finger_joint2"}
    q1, q2 = panda.sample_uniform(2, 0)
    path = write_request(panda, q1, q2, tmp_path / "r.yaml")
    start, goal = read_request(path, panda)
    assert start == pytest.approx(q1) and goal == pytest.approx(q2)
    # names in another order, with the fingers
    names = list(panda.joint_names[::-1]) + ["panda_finger_joint1"]
    data = {
        "start_state": {"joint_state": {"name": names, "position": list(q1[::-1]) + [0.01]}},
        "goal_constraints": [
            {
                "joint_constraints": [
                    {"joint_name": n, "position": float(v)} for n, v in zip(panda.joint_names, q2)
                ]
            }
        ],
    }
    start, _ = request_from_dict(data, panda)
    assert start == pytest.approx(q1)


def _request(robot, start_names=None, goal=True):
    names = list(start_names or robot.joint_names)
    data = {"start_state": {"joint_state": {"name": names, "position": [0.0] * len(names)}}}
    if goal:
        data["goal_constraints"] = [
            {"joint_constraints": [{"joint_name": n, "position": 0.0} for n in robot.joint_names]}
        ]
    return data


def test_request_errors(lshape, tmp_path):
    with pytest.raises(RequestError, match="unknown joint 'elbow' for lshape"):
        request_from_dict(_request(lshape, list(lshape.joint_names) + ["elbow"]), lshape)
    with pytest.raises(RequestError, match="no value for roll"):
        request_from_dict(_request(lshape, lshape.joint_names[:-1]), lshape)
    with pytest.raises(RequestError, match="no goal_constraints"):
        request_from_dict(_request(lshape, goal=False), lshape)
    with pytest.raises(RequestError, match="no start_state.joint_state"):
        request_from_dict({"goal_constraints": []}, lshape)
    far = _request(lshape)
    far["goal_constraints"][0]["joint_constraints"][0]["position"] = 9.0
    with pytest.raises(ConfigurationError, match="outside the bounds of x"):
        request_from_dict(far, lshape)
    bad = tmp_path / "r.yaml"
    bad.write_text("start_state: {joint_state: {name: [x], position: [1, 2]}}")
    with pytest.raises(RequestError, match="1 names but 2 positions"):
        read_request(bad, lshape)
