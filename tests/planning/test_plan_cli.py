import json
from pathlib import Path

import pytest
from planning_helpers import random_model

import sv_planning as sv
from sv_planning.cli import main
from sv_planning.learn.checkpoint import save_checkpoint

DATA = Path(sv.__file__).parent / "planning" / "data"


def _last_json(capsys):
    out = capsys.readouterr().out.strip().splitlines()
    return json.loads(out[-1])


def test_plan_builtin_scene_euclidean(capsys, by_count):
    rc = main(
        [
            "plan",
            "--robot",
            "lshape",
            "--scene",
            "window",
            "--planner",
            "rrtconnect",
            "--metric",
            "euclidean",
            "--time",
            "20",
            "--seed",
            "0",
            "--quiet",
            "--json",
        ]
    )
    assert rc == 0
    result = _last_json(capsys)
    for key in (
        "solved",
        "exact",
        "time",
        "path_length",
        "path_sv",
        "collision_checks",
        "metric_calls",
    ):
        assert key in result
    assert result["solved"] and result["exact"] and result["collision_checks"] > 0


@pytest.mark.parametrize("metric", ["sv", "prefilter"])
def test_plan_moveit_files_with_a_model(metric, lshape, tmp_path, capsys, by_count):
    model = random_model(6, lshape.lower, lshape.upper, name="lshape")
    ckpt = save_checkpoint(
        tmp_path / "ckpt",
        model.net,
        robot={
            "name": "lshape",
            "dof": 6,
            "lower": list(lshape.lower),
            "upper": list(lshape.upper),
            "joint_names": list(lshape.joint_names),
        },
        label={"resolution": 0.05, "steps": 10, "labeler_version": "test"},
    )
    rc = main(
        [
            "plan",
            "--robot",
            "lshape",
            "--scene",
            str(DATA / "lshape_window_scene.yaml"),
            "--request",
            str(DATA / "lshape_window_request.yaml"),
            "--planner",
            "rrtconnect",
            "--metric",
            metric,
            "--width",
            "16",
            "--model",
            str(ckpt),
            "--time",
            "20",
            "--quiet",
            "--json",
        ]
    )
    assert rc == 0
    result = _last_json(capsys)
    assert result["solved"] and result["path_sv"] > 0 and result["metric_calls"] > 0


def test_plan_errors(capsys, tmp_path):
    assert main(["plan", "--robot", "panda", "--scene", "kitchen", "--metric", "euclidean"]) == 2
    assert "built-in scenes: table, shelf, cage, box" in capsys.readouterr().err
    assert (
        main(
            [
                "plan",
                "--robot",
                "lshape",
                "--scene",
                str(DATA / "lshape_window_scene.yaml"),
                "--metric",
                "euclidean",
            ]
        )
        == 2
    )
    assert "needs --request" in capsys.readouterr().err


@pytest.mark.parametrize(
    "planner", ["lazyprmheaviest", "prmcomponents", "rrtretry", "rrtconnectbackoff"]
)
def test_plan_with_every_planner_and_the_workspace_validator(planner, capsys, by_count):
    args = ["plan", "--robot", "lshape", "--scene", "window", "--planner", planner,
            "--metric", "sv", "--model", "fast1", "--time", "20", "--quiet",
            "--workspace-resolution", "0.05", "--json"]  # fmt: skip
    assert main(args) == 0
    result = _last_json(capsys)
    assert result["exact"] and result["collision_checks"] > 0 and result["metric_calls"] > 0
    assert result["motion_validator"] == "workspace 0.05 m"
    assert result["planner"].lower() == f"{planner}[sv]"


def test_plan_range(capsys, by_count):
    base = ["plan", "--robot", "lshape", "--scene", "window", "--metric", "euclidean",
            "--time", "20", "--quiet", "--json"]  # fmt: skip
    assert main(base + ["--planner", "rrt", "--range", "2%"]) == 0
    short = _last_json(capsys)
    assert main(base + ["--planner", "rrt"]) == 0
    default = _last_json(capsys)
    # the path is the tree's branch: no step longer than 2 % of the L-shape's extent
    assert short["exact"] and default["exact"]
    step = short["path_length"] / (short["waypoints"] - 1)
    assert step <= 0.02 * 12.0597 + 1e-9
    assert default["path_length"] / (default["waypoints"] - 1) > 0.02 * 12.0597
    assert main(base + ["--planner", "prm", "--range", "2%"]) == 2
    assert (
        "--range is for rrt, rrtretry, rrtconnect, rrtconnectbackoff, not prm"
        in capsys.readouterr().err
    )
    assert main(base + ["--planner", "rrt", "--range=-1"]) == 2
    assert "range must be a positive C-space length" in capsys.readouterr().err


def test_plan_defaults_to_the_configuration_the_benchmarks_favour(capsys):
    args = ["plan", "--robot", "lshape", "--scene", "window", "--time", "5", "--quiet", "--json"]
    assert main(args) == 0
    result = _last_json(capsys)
    assert result["planner"] == "RRTConnectBackoff[embedding]"
    assert result["metric"] == "embedding" and result["motion_validator"] == "workspace 0.07 m"
    assert result["model"] == "fast1"
    assert main(args + ["--model", "fast"]) == 0  # a network named: SV′ of it, prefiltered
    result = _last_json(capsys)
    assert result["planner"] == "RRTConnectBackoff[prefilter]" and result["model"] == "fast"
    assert main(args + ["--paper"]) == 0
    result = _last_json(capsys)
    assert result["planner"] == "RRTConnectBackoff[sv]"
    assert result["motion_validator"].startswith("C-space") and result["model"] == "default"


@pytest.mark.parametrize("time", ["0", "-1", "nan"])
def test_plan_refuses_a_time_limit_that_is_not_positive(time, capsys):
    args = ["plan", "--robot", "lshape", "--scene", "window", "--time", time, "--quiet"]
    assert main(args) == 2
    assert "--time must be a positive number of seconds" in capsys.readouterr().err


@pytest.mark.parametrize("metric", ["embedding", "prefilter-embedding"])
def test_plan_with_the_embedding(metric, capsys, by_count):
    rc = main(["plan", "--robot", "lshape", "--scene", "window", "--planner", "rrtconnect",
               "--metric", metric, "--time", "20", "--quiet", "--json"])  # fmt: skip
    assert rc == 0
    result = _last_json(capsys)
    assert result["solved"] and result["metric"] == metric and result["metric_calls"] > 0


def test_a_robot_without_a_shipped_embedding_defaults_to_the_prefiltered_network(tmp_path):
    from argparse import Namespace

    from sv_planning.cli._common import RECOMMENDED, resolve_configuration, ships_embedding
    from sv_planning.learn.checkpoint import MODELS_DIR

    assert RECOMMENDED["metric"] == "embedding"
    assert all(ships_embedding(name) for name in ("lshape", "iiwa14", "panda"))
    urdf = tmp_path / "arm.urdf"  # never read: the choice goes by the robot's name
    embedding = str(MODELS_DIR / "panda" / "embed")  # an embedding checkpoint as the model
    for robot, given, expected in (("panda", None, "embedding"), (str(urdf), None, "prefilter"),
                                   ("panda", "fast", "prefilter"),
                                   (str(urdf), embedding, "embedding")):  # fmt: skip
        args = Namespace(robot=robot, model=given, paper=False, ompl_validator=False,
                         workspace_resolution=None, metric=None, metrics=None)  # fmt: skip
        resolve_configuration(args)
        assert (args.metric, args.metrics) == (expected, f"{expected},euclidean")
        assert args.model == (given or "fast1") and args.workspace_resolution == 0.07


def test_every_metric_labels_its_path_by_its_own_name():
    from sv_planning.cli.plan import LABELS, path_label
    from sv_planning.planning.factories import METRICS

    assert set(LABELS) == set(METRICS)
    labels = [path_label(m) for m in METRICS]
    assert len(set(labels)) == len(labels)  # two metrics' paths never share a name
    assert path_label("embedding") == "SV′ (embedding)"
    assert "prefilter-embedding" in path_label("prefilter-embedding")
    assert (path_label("sv"), path_label("euclidean")) == ("SV′", "Euclidean")


def test_plan_compare_plans_the_same_problem_with_the_second_metric(capsys, by_count):
    args = ["plan", "--robot", "lshape", "--scene", "window", "--planner", "rrtconnect",
            "--time", "20", "--compare", "euclidean", "--quiet", "--json"]  # fmt: skip
    assert main(args) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    result = json.loads(lines[-1])
    assert result["metric"] == "embedding" and result["compare"]["metric"] == "euclidean"
    assert result["compare"]["planner"] == "RRTConnect[euclidean]"
    assert result["solved"] and result["compare"]["solved"]
    assert any(line.startswith("metric       embedding (lshape/embed)") for line in lines)
    compare = next(line for line in lines if line.startswith("compare      "))
    assert compare.startswith("compare      euclidean: ")
    assert f"{result['compare']['waypoints']} waypoints" in compare
