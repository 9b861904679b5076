"""A robot the project does not ship, the UR5 of example-robot-data, through the whole CLI.

label -> train -> evaluate -> plan --model -> benchmark, at sizes that keep the walk short
(a coarse grid, a few hundred pairs, a tiny network), the same with an embedding trained on
the labels (the default metric once it is the model), then the refusals: a checkpoint for
the UR5 is refused for another 6-DOF robot, and for the UR5 once one of its meshes changed
(unless --allow-changed-robot).
"""

import contextlib
import io
import json
import shutil
import sqlite3
import warnings

import numpy as np
import pytest

from sv_planning import SVPlanningError, SweptVolumeLabeler, load_robot
from sv_planning.cli import main
from sv_planning.learn import CheckpointError, DatasetSpec, SVModel, build_dataset, load_dataset
from sv_planning.robots import RobotChangedError, RobotSpec, example_robot_data_share
from sv_planning.sweep.shapes import pack_robot

SHARE = example_robot_data_share()
UR = SHARE / "example-robot-data" / "robots" / "ur_description"
URDF, SRDF = UR / "urdf" / "ur5_robot.urdf", UR / "srdf" / "ur5.srdf"
ROBOT = ["--robot", str(URDF), "--srdf", str(SRDF), "--package-dir", str(SHARE)]
GRID = ["--resolution", "0.1", "--steps", "20"]

pytestmark = pytest.mark.filterwarnings("ignore:mesh .* is not convex")


def run(*argv):
    """``sv-planning ARGV`` in this process: (exit status, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main([str(a) for a in argv])
    return status, out.getvalue(), err.getvalue()


def ok(*argv) -> str:
    status, out, err = run(*argv)
    assert status == 0, err
    return out


@pytest.fixture(scope="module")
def walk(tmp_path_factory):
    """The UR5 labeled, trained and evaluated from the command line; the folders made."""
    root = tmp_path_factory.mktemp("ur5")
    common = [*ROBOT, *GRID, "--workers", "1", "--quiet"]
    ok("label", *common, "--pairs", 300, "--shard-size", 100, "--out", root / "train")
    ok("label", *common, "--pairs", 100, "--seed", 1, "--out", root / "test")
    ok("train", "--data", root / "train", "--out", root / "model", "--hidden", "32,32",
       "--epochs", 3, "--device", "cpu", "--quiet")  # fmt: skip
    ok("train", "--recipe", "embed", "--data", root / "train", "--out", root / "embed",
       "--distil", 500, "--teacher", root / "model", "--hidden", "32,32", "--epochs", 3,
       "--device", "cpu", "--quiet")  # fmt: skip
    evaluated = ok("evaluate", "--model", root / "model", "--data", f"held-out={root / 'test'}",
                   "--json")  # fmt: skip
    return {"root": root, "evaluate": evaluated}


def test_the_manifest_records_the_robot_spec_and_its_hash(walk):
    manifest = json.loads((walk["root"] / "train" / "manifest.json").read_text())
    robot = load_robot(URDF, srdf=SRDF, package_dirs=[SHARE])
    spec = manifest["spec"]["robot"]
    assert spec["urdf"] == str(URDF) and spec["srdf"] == str(SRDF)
    assert spec["package_dirs"] == [str(SHARE)] and spec["name"] == "ur5"
    assert spec["sha256"] == manifest["robot"]["sha256"] == robot.spec.sha256
    assert manifest["complete"] and manifest["rows"] == 300
    ds = load_dataset(walk["root"] / "train")
    assert ds.robot_spec == robot.spec
    assert load_robot(ds.robot_spec).joint_names == robot.joint_names


def test_the_checkpoint_records_the_spec_and_evaluate_prints_numbers(walk):
    model = SVModel.load(walk["root"] / "model", load_robot(URDF, srdf=SRDF, package_dirs=[SHARE]))
    assert model.robot_name == "ur5" and model.dof == 6
    assert model.meta["robot"]["sha256"] == model.robot_spec.sha256
    assert model.robot_spec.urdf == str(URDF)
    results = json.loads(walk["evaluate"].strip().splitlines()[-1])["held-out"]
    assert results["rows"] == 100
    assert all(np.isfinite(results[k]) for k in ("mae", "mre", "r2", "spearman"))
    assert "MAE" in walk["evaluate"] and "held-out" in walk["evaluate"]


def test_plan_with_the_checkpoint_on_a_generated_table(walk, by_count):
    out = ok("plan", *ROBOT, "--scene", "table", "--model", walk["root"] / "model",
             "--metric", "sv", "--time", 2, "--quiet", "--json")  # fmt: skip
    result = json.loads(out.strip().splitlines()[-1])
    assert result["robot"] == "ur5" and result["metric"] == "sv"
    assert result["status"] and result["collision_checks"] > 0 and result["metric_calls"] > 0
    assert result["solved"] and result["path_sv"] > 0


def test_a_one_run_benchmark_writes_runs(walk):
    out_dir = walk["root"] / "bench"
    ok("benchmark", *ROBOT, "--scenes", "table", "--planners", "prm", "--metrics", "sv",
       "--runs", 1, "--time", 0.5, "--model", walk["root"] / "model", "--no-reference",
       "--out", out_dir, "--quiet")  # fmt: skip
    with sqlite3.connect(out_dir / "ur5.db") as db:
        assert db.execute("SELECT COUNT(*) FROM runs").fetchone()[0] == 1
    assert (out_dir / "ur5_time.png").is_file()


def test_an_embedding_of_the_ur5_is_the_metric_once_it_is_the_model(walk, by_count):
    embedding = walk["root"] / "embed"
    meta = json.loads((embedding / "checkpoint.json").read_text())
    distilled = meta["dataset"]["distilled"]  # extra motions labeled by the UR5's own network
    assert distilled["rows"] == 500 and distilled["teacher"] == str(walk["root"] / "model")
    out = ok("plan", *ROBOT, "--scene", "table", "--model", embedding, "--time", 2, "--quiet",
             "--json")  # fmt: skip
    result = json.loads(out.strip().splitlines()[-1])
    assert result["metric"] == "embedding" and result["planner"].endswith("[embedding]")
    assert result["metric_calls"] > 0
    assert result["solved"] and result["path_sv"] > 0  # the path weighed by the embedding itself
    out_dir = walk["root"] / "bench-embed"
    ok("benchmark", *ROBOT, "--scenes", "table", "--planners", "prm", "--runs", 1,
       "--time", 0.5, "--model", embedding, "--no-reference", "--out", out_dir, "--quiet")  # fmt: skip
    with sqlite3.connect(out_dir / "ur5.db") as db:
        names = {n for (n,) in db.execute("SELECT name FROM plannerConfigs")}
    assert {n.removeprefix("geometric_") for n in names} == {"PRM[embedding]", "PRM[euclidean]"}
    # a pairwise metric with the embedding, or the embedding with none: said, nothing planned
    status, _, err = run("plan", *ROBOT, "--scene", "table", "--model", embedding,
                         "--metric", "prefilter", "--quiet")  # fmt: skip
    assert status == 2 and "is a swept-volume embedding" in err
    status, out, err = run("plan", *ROBOT, "--scene", "table", "--model", embedding,
                           "--compare", "sv", "--quiet")  # fmt: skip
    assert status == 2 and "is a swept-volume embedding" in err and "status" not in out
    status, _, err = run("plan", *ROBOT, "--scene", "table", "--metric", "embedding", "--quiet")
    assert status == 2 and "no pretrained 'embed' model for 'ur5'" in err
    assert "train an embedding" in err and "--model DIR" in err


def test_a_ur5_checkpoint_is_refused_for_another_six_dof_robot(walk):
    model = walk["root"] / "model"
    ur3 = ["--robot", UR / "urdf" / "ur3_robot.urdf", "--package-dir", SHARE]
    status, _, err = run("plan", *ur3, "--scene", "table", "--model", model, "--quiet")
    assert status == 2 and "made for 'ur5'" in err and "'ur3'" in err
    with pytest.raises(CheckpointError, match="made for 'ur5'"):
        SVModel.load(model, load_robot("lshape"))


def test_a_changed_mesh_is_refused_unless_allowed(walk, tmp_path):
    # the same URDF and name, one collision mesh swapped: only the content hash differs
    pkg = _changed_ur5(tmp_path)
    changed = ["--robot", URDF, "--srdf", SRDF, "--package-dir", pkg]
    model = walk["root"] / "model"
    plan = ["plan", *changed, "--scene", "table", "--model", model, "--time", 0.5, "--quiet"]
    status, _, err = run(*plan)
    assert status == 2 and "changed since training" in err and "--allow-changed-robot" in err
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert run(*plan, "--allow-changed-robot")[0] == 0
    assert any("used anyway" in str(w.message) for w in caught)
    robot = load_robot(URDF, srdf=SRDF, package_dirs=[pkg])
    with pytest.raises(CheckpointError, match="changed since training"):
        SVModel.load(model, robot)
    with pytest.warns(UserWarning, match="used anyway"):
        assert SVModel.load(model, robot, allow_changed_robot=True).robot_name == "ur5"
    # a description that recorded the old hash is refused by load_robot itself
    with pytest.raises(RobotChangedError, match="changed since it was described"):
        load_robot(RobotSpec(**{**robot.spec.to_dict(), "package_dirs": (str(pkg),),
                                "sha256": load_dataset(walk["root"] / "train").robot_spec.sha256}))  # fmt: skip


def _changed_ur5(tmp_path):
    """A package folder whose UR5 has one collision mesh swapped (same URDF, same name)."""
    pkg = tmp_path / "pkg"
    meshes = pkg / "example-robot-data" / "robots" / "ur_description" / "meshes" / "ur5"
    shutil.copytree(UR / "meshes" / "ur5" / "collision", meshes / "collision")
    shutil.copy(UR / "meshes" / "ur3" / "collision" / "wrist3.stl", meshes / "collision")
    return pkg


def test_train_finds_moved_files_with_robot_and_refuses_changed_ones(walk, tmp_path):
    tiny = ["--hidden", "8", "--epochs", 1, "--device", "cpu", "--quiet"]
    ok("train", "--data", walk["root"] / "train", "--out", tmp_path / "m", *ROBOT, *tiny)
    meta = json.loads((tmp_path / "m" / "checkpoint.json").read_text())
    labeled = load_dataset(walk["root"] / "train").robot_spec
    assert meta["robot"]["sha256"] == labeled.sha256
    changed = ["--robot", URDF, "--srdf", SRDF, "--package-dir", _changed_ur5(tmp_path)]
    train = ["train", "--data", walk["root"] / "train", "--out", tmp_path / "c", *changed, *tiny]
    status, _, err = run(*train)
    assert status == 2 and "the robot changed since" in err
    ok(*train, "--allow-changed-robot")
    # the checkpoint describes the robot the labels were made for
    assert json.loads((tmp_path / "c" / "checkpoint.json").read_text())["robot"]["sha256"] == (
        labeled.sha256
    )
    status, _, err = run("train", "--data", walk["root"] / "train", "--out", tmp_path / "x",
                         "--robot", UR / "urdf" / "ur3_robot.urdf", "--package-dir", SHARE, *tiny)  # fmt: skip
    assert status == 2 and "holds motions of 'ur5'" in err


def test_the_ur5_collision_meshes_are_not_convex_and_the_labeler_warns():
    robot = load_robot(URDF, srdf=SRDF, package_dirs=[SHARE])
    excess = pack_robot(robot, 0.1).hull_excess
    assert set(excess) >= {"upper_arm_link_0", "forearm_link_0"}
    assert max(excess.values()) > 0.3  # the hulls of the long links are far larger
    with pytest.warns(UserWarning, match="forearm_link_0.* is not convex"):
        SweptVolumeLabeler(robot, resolution=0.1, steps=4)


def test_locked_joints_from_the_shell_and_python(tmp_path):
    out = ok("sweep", *ROBOT, "--lock-joint", "wrist_3_joint=0.5", "--q1", *[0] * 5,
             "--q2", *[0.5] * 5, *GRID, "--json")  # fmt: skip
    assert json.loads(out.strip().splitlines()[-1])["cells"] > 0
    spec = RobotSpec(name="ur5", urdf=str(URDF), package_dirs=(str(SHARE),),
                     locked_joints={"wrist_3_joint": 0.5})  # fmt: skip
    robot = load_robot(spec)
    assert robot.dof == 5 and "wrist_3_joint" not in robot.joint_names
    assert robot.spec.locked_joints == (("wrist_3_joint", 0.5),)
    ds = DatasetSpec(robot=spec, pairs=20, resolution=0.1, steps=4, shard_size=10)
    manifest = build_dataset(ds, tmp_path / "d", workers=2, progress=False)  # spawned workers
    assert manifest["spec"]["robot"]["locked_joints"] == {"wrist_3_joint": 0.5}
    one = build_dataset(ds, tmp_path / "one", workers=1, progress=False)
    assert manifest["shards"] == one["shards"]  # the same rows, in whichever order they came


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--lock-joint", "wrist_3_joint"], "expected NAME=VALUE"),
        (["--lock-joint", "wrist_3_joint=abc"], "expected NAME=VALUE"),
        (["--lock-joint", "no_such_joint=0"], "has no such joint"),
        (["--lock-joint", "elbow_joint=9"], "outside its limits"),
        (["--srdf", "/no/such.srdf"], "SRDF file not found"),
        (["--package-dir", "/no/such/folder"], "package folder not found"),
    ],
)
def test_bad_robot_options_are_refused(extra, message, tmp_path):
    argv = ["label", "--robot", URDF, "--package-dir", SHARE, *extra, "--pairs", 2,
            "--out", tmp_path / "d", "--quiet"]  # fmt: skip
    status, _, err = run(*argv)
    assert status == 2 and message in err


def test_meshes_without_their_package_folder_are_refused_with_a_hint():
    with pytest.raises(SVPlanningError, match="could not be found.*--package-dir"):
        load_robot(URDF)
    status, _, err = run("sweep", "--robot", "lshape", "--srdf", SRDF, "--q1", *[0] * 6,
                         "--q2", *[0] * 6)  # fmt: skip
    assert status == 2 and "built-in robot" in err


def test_a_teacher_for_another_robot_is_refused_before_any_training(walk, tmp_path):
    from sv_planning.learn.checkpoint import MODELS_DIR

    out = tmp_path / "embed"
    status, _, err = run("train", "--recipe", "embed", "--data", walk["root"] / "train",
                         "--out", out, "--distil", 100, "--teacher", MODELS_DIR / "lshape" / "fast",
                         "--quiet")  # fmt: skip
    assert status == 2 and "made for 'lshape'" in err and not out.exists()
