"""RobotSpec: a robot as data, its content hash, and where datasets and checkpoints use it."""

import json
import shutil

import numpy as np
import pytest

from sv_planning import RobotDescriptionError, UnknownRobotError, load_robot
from sv_planning.learn import CheckpointError, DatasetError, DatasetSpec, build_dataset
from sv_planning.learn.checkpoint import check_robot
from sv_planning.learn.dataset import load_dataset
from sv_planning.robots import RobotChangedError, RobotSpec, example_robot_data_share, robot_spec

SHARE = example_robot_data_share()
PANDA = SHARE / "example-robot-data" / "robots" / "panda_description"


@pytest.mark.parametrize("name", ["lshape", "iiwa14", "panda"])
def test_built_in_robots_carry_a_spec_with_a_hash(name):
    robot = load_robot(name)
    assert robot.spec == RobotSpec(name=name, sha256=robot.spec.sha256)
    assert robot.spec.is_builtin and len(robot.spec.sha256) == 64
    assert load_robot(robot.spec).spec == robot.spec  # a spec with its hash loads again


def test_the_panda_hash_covers_its_urdf_srdf_and_meshes():
    # the built-in Panda is the URDF of example-robot-data: the same files, the same hash
    fingers = {"panda_finger_joint1": 0.04, "panda_finger_joint2": 0.04}
    urdf = load_robot(
        PANDA / "urdf" / "panda.urdf",
        srdf=PANDA / "srdf" / "panda.srdf",
        package_dirs=[SHARE],
        locked_joints=fingers,
        name="panda",
    )
    assert urdf.spec.sha256 == load_robot("panda").spec.sha256
    without_srdf = load_robot(PANDA / "urdf" / "panda.urdf", package_dirs=[SHARE],
                              locked_joints=fingers)  # fmt: skip
    assert without_srdf.spec.sha256 != urdf.spec.sha256


def test_a_changed_mesh_changes_the_hash_a_moved_copy_keeps_it(tmp_path):
    copy = tmp_path / "share"
    shutil.copytree(SHARE / "example-robot-data" / "robots" / "panda_description",
                    copy / "example-robot-data" / "robots" / "panda_description")  # fmt: skip
    base = copy / "example-robot-data" / "robots" / "panda_description"
    spec = RobotSpec(urdf=str(base / "urdf" / "panda.urdf"), package_dirs=(str(copy),),
                     locked_joints={"panda_finger_joint1": 0.04, "panda_finger_joint2": 0.04})  # fmt: skip
    original = RobotSpec(urdf=str(PANDA / "urdf" / "panda.urdf"), package_dirs=(str(SHARE),),
                         locked_joints=dict(spec.locked_joints))  # fmt: skip
    before = load_robot(spec).spec
    assert before.sha256 == load_robot(original).spec.sha256  # contents, not places
    mesh = next((base / "meshes" / "collision").glob("link4.*"))
    shutil.copy(next((base / "meshes" / "collision").glob("link3.*")), mesh)
    after = load_robot(spec).spec
    assert after.sha256 != before.sha256
    with pytest.raises(RobotChangedError, match="changed since it was described"):
        load_robot(before)


def test_json_round_trip():
    spec = RobotSpec(name="panda", urdf=str(PANDA / "urdf" / "panda.urdf"),
                     srdf=str(PANDA / "srdf" / "panda.srdf"), package_dirs=[str(SHARE)],
                     locked_joints={"panda_finger_joint1": 0.04}, sha256="a" * 64)  # fmt: skip
    data = json.loads(json.dumps(spec.to_dict()))
    assert data["locked_joints"] == {"panda_finger_joint1": 0.04}
    assert RobotSpec.from_dict(data) == spec and hash(spec) == hash(RobotSpec.from_dict(data))
    assert robot_spec("panda") == RobotSpec(name="panda")
    assert robot_spec(data) == spec
    assert RobotSpec.from_dict({"name": "lshape", "sha256": None}) == RobotSpec(name="lshape")


def test_relative_paths_become_absolute(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    spec = RobotSpec(urdf="robot.urdf", srdf="robot.srdf", package_dirs=["pkg"])
    assert spec.urdf == str(tmp_path / "robot.urdf")
    assert spec.package_dirs == (str(tmp_path / "pkg"),)


@pytest.mark.parametrize(
    "fields, message",
    [
        ({}, "a built-in name or a URDF path"),
        ({"name": "panda", "srdf": "x.srdf"}, "built-in robot"),
        ({"urdf": "r.urdf", "locked_joints": {"j": "open"}}, "locked at a number"),
        ({"urdf": "r.urdf", "locked_joints": {"j": float("nan")}}, "finite value"),
        ({"urdf": "r.urdf", "locked_joints": "j"}, "mapping of joint names"),
        ({"urdf": "r.urdf", "package_dirs": "/one/folder"}, "list of folders"),
        ({"name": "lshape", "sha256": "abc"}, "64 lowercase hex"),
        ({"name": ""}, "non-empty string"),
    ],
)
def test_malformed_specs_are_refused(fields, message):
    with pytest.raises(RobotDescriptionError, match=message):
        RobotSpec(**fields)


def test_unknown_fields_and_names_are_refused():
    with pytest.raises(RobotDescriptionError, match="unknown robot spec fields"):
        RobotSpec.from_dict({"name": "lshape", "mass": 3})
    with pytest.raises(UnknownRobotError, match="unknown built-in robot"):
        load_robot(RobotSpec(name="r2d2"))
    with pytest.raises(UnknownRobotError, match="unknown robot"):
        robot_spec("r2d2")
    with pytest.raises(RobotDescriptionError, match="RobotSpec already"):
        load_robot(RobotSpec(name="lshape"), srdf="x.srdf")


def test_dataset_spec_takes_a_spec_a_name_or_its_data(tmp_path):
    spec = DatasetSpec(robot="lshape", pairs=20, resolution=0.1, steps=4, shard_size=10)
    assert spec.robot == RobotSpec(name="lshape")
    assert DatasetSpec(**spec.to_dict()) == spec
    manifest = build_dataset(spec, tmp_path / "d", workers=1, progress=False)
    assert manifest["spec"]["robot"] == load_robot("lshape").spec.to_dict()
    assert load_dataset(tmp_path / "d").robot_spec == load_robot("lshape").spec


def test_old_manifests_with_a_plain_name_still_load_and_resume(tmp_path):
    spec = DatasetSpec(robot="lshape", pairs=20, resolution=0.1, steps=4, shard_size=10)
    out = tmp_path / "d"
    build_dataset(spec, out, workers=1, progress=False)
    path = out / "manifest.json"
    manifest = json.loads(path.read_text())
    manifest["spec"]["robot"] = "lshape"  # as written before robots were described as data
    for key in ("spec", "sha256"):
        del manifest["robot"][key]
    first = manifest["shards"].pop("shard-00001.npz")
    manifest["complete"] = False
    path.write_text(json.dumps(manifest))
    resumed = build_dataset(spec, out, workers=1, progress=False)  # resumes, adds no hash
    assert resumed["complete"] and resumed["shards"]["shard-00001.npz"] == first
    ds = load_dataset(out)
    assert ds.robot_spec == RobotSpec(name="lshape") and len(ds) == 20


def test_resuming_after_the_robot_changed_is_refused(tmp_path):
    spec = DatasetSpec(robot="lshape", pairs=20, resolution=0.1, steps=4, shard_size=10)
    out = tmp_path / "d"
    build_dataset(spec, out, workers=1, progress=False)
    path = out / "manifest.json"
    manifest = json.loads(path.read_text())
    manifest["spec"]["robot"]["sha256"] = "0" * 64
    path.write_text(json.dumps(manifest))
    with pytest.raises(DatasetError, match="changed since; label into a new folder"):
        build_dataset(spec, out, workers=1, progress=False)


def _meta(robot, **changes):
    record = {"name": robot.name, "dof": robot.dof, "lower": robot.lower.tolist(),
              "upper": robot.upper.tolist(), "spec": robot.spec.to_dict(),
              "sha256": robot.spec.sha256}  # fmt: skip
    return {"robot": {**record, **changes}}


def test_check_robot_compares_name_locks_and_hash():
    robot = load_robot("panda")
    check_robot(_meta(robot), robot, "ckpt")
    check_robot(_meta(robot, sha256=None, spec=None), robot, "ckpt")  # before hashes: by name
    with pytest.raises(CheckpointError, match="changed since training"):
        check_robot(_meta(robot, sha256="1" * 64), robot, "ckpt")
    with pytest.warns(UserWarning, match="used anyway"):
        check_robot(_meta(robot, sha256="1" * 64), robot, "ckpt", allow_changed_robot=True)
    with pytest.raises(CheckpointError, match="made for 'iiwa14'"):
        check_robot(_meta(load_robot("iiwa14")), robot, "ckpt")
    fingers = {"panda_finger_joint1": 0.04, "panda_finger_joint2": 0.04}
    closed = {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}
    kw = dict(srdf=PANDA / "srdf" / "panda.srdf", package_dirs=[SHARE], name="panda")
    made = load_robot(PANDA / "urdf" / "panda.urdf", locked_joints=fingers, **kw)
    other = load_robot(PANDA / "urdf" / "panda.urdf", locked_joints=closed, **kw)
    assert np.array_equal(made.lower, other.lower)
    with pytest.raises(CheckpointError, match="locked joints"):
        check_robot(_meta(made), other, "ckpt")


def test_shipped_checkpoints_without_a_hash_still_load():
    from sv_planning import load_pretrained

    for name in ("lshape", "iiwa14", "panda"):
        model = load_pretrained(load_robot(name), "fast")
        assert model.robot_name == name
