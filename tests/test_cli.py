import json

import numpy as np
import pytest

from sv_planning.cli import main


def test_sweep_prints_volume_and_json(capsys):
    code = main(
        [
            "sweep",
            "--robot",
            "lshape",
            "--q1",
            *"0 0 0 0 0 0".split(),
            "--q2",
            *"0.5 0 0 1 0 0".split(),
            "--resolution",
            "0.05",
            "--json",
        ]
    )
    assert code == 0
    out = capsys.readouterr().out
    result = json.loads(out.strip().splitlines()[-1])
    assert result["robot"] == "lshape"
    # a second code path: the labeler called directly on the same motion and grid
    from sv_planning import SweptVolumeLabeler, load_robot

    lshape = load_robot("lshape")
    q1, q2 = np.zeros(6), np.array([0.5, 0, 0, 1, 0, 0])
    labeler = SweptVolumeLabeler(lshape, resolution=0.05)
    assert result["sv"] == pytest.approx(labeler.volume(q1, q2), rel=1e-12)
    assert result["cells"] == len(labeler.cells(q1, q2))
    assert result["sv"] > 1.5 * labeler.pose_volume(q1)  # the motion sweeps, q2 counts
    assert (result["resolution"], result["steps"]) == (0.05, 100)


def test_sweep_steps_and_resolution_reach_the_labeler(capsys):
    from sv_planning import SweptVolumeLabeler, load_robot

    lshape = load_robot("lshape")
    q1, q2 = np.zeros(6), np.array([0.5, 0, 0, 1, 0, 0])
    seen = {}
    for steps, resolution in ((2, 0.05), (100, 0.05), (100, 0.04)):
        args = ["sweep", "--robot", "lshape", "--q1", *map(str, q1), "--q2", *map(str, q2),
                "--resolution", str(resolution), "--steps", str(steps), "--json"]  # fmt: skip
        assert main(args) == 0
        result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
        labeler = SweptVolumeLabeler(lshape, resolution=resolution, steps=steps)
        assert result["cells"] == len(labeler.cells(q1, q2))
        assert (result["steps"], result["resolution"]) == (steps, resolution)
        seen[steps, resolution] = result["cells"]
    # two poses cover fewer cubes than a hundred along the same motion; a finer grid more
    assert seen[2, 0.05] < seen[100, 0.05] < seen[100, 0.04]


def test_sweep_bad_input_exit_2(capsys):
    code = main(["sweep", "--robot", "lshape", "--q1", "0", "--q2", "0"])
    assert code == 2
    assert "shape (6,)" in capsys.readouterr().err


def test_sweep_unknown_robot(capsys):
    assert main(["sweep", "--robot", "kuka", "--q1", "0", "--q2", "0"]) == 2
    assert "unknown robot 'kuka'" in capsys.readouterr().err


def test_demo_runs_both_parts(capsys, tmp_path):
    assert (
        main(
            [
                "demo",
                "--pairs",
                "2",
                "--seeds",
                "1",
                "--time",
                "1",
                "--quiet",
                "--json",
                "--out",
                str(tmp_path),
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    result = json.loads(out.strip().splitlines()[-1])
    # the default metric, named in the header and on the SV′ side's rows of the detail table
    assert "planning, 1.0 s per run: the SV′ embedding" in out
    rows_of = [line.split() for line in out.splitlines() if line.startswith("lshape  rrt ")]
    detail = [words[2] for words in rows_of if not words[2].isdigit()]  # not the paired table's
    assert sorted(detail) == ["embedding", "euclidean"]
    assert {r["robot"] for r in result["labels"]} == {"lshape", "iiwa14", "panda"}
    assert all(r["sv_mean"] > 0 for r in result["labels"])
    rows = {(r["robot"], r["planner"], r["metric"]): r for r in result["planning"]}
    planners = ("lazyprmheaviest", "rrt", "rrtconnectbackoff")
    assert set(rows) == {
        (robot, p, m)
        for robot in ("panda", "iiwa14", "lshape")
        for p in planners
        for m in ("sv", "euclidean")
    }
    # the Panda: the shipped problem once per seed, one generated bookshelf problem
    assert all(rows[("panda", p, m)]["runs"] == 2 for _, p, m in rows)
    assert all(rows[("lshape", p, m)]["runs"] == 1 for _, p, m in rows)
    assert result["configuration"] == {
        "metric": "embedding", "model": "fast1", "workspace_resolution": 0.07
    }  # fmt: skip
    # the paired table agrees with the per-metric rows it is made of
    for r in result["paired"]:
        key = (r["robot"], r["planner"])
        assert r["solved_sv"] == rows[key + ("sv",)]["solved"]
        assert r["solved_euclidean"] == rows[key + ("euclidean",)]["solved"]
        assert (r["checks_ratio"] is None) == (r["both_solved"] == 0)
    assert (tmp_path / "demo_planning.png").stat().st_size > 1000


def test_literal_choices_match_the_registries():
    # the parser names planners and recipes literally (it imports neither torch nor OMPL)
    from sv_planning.cli import build_parser
    from sv_planning.learn.embed_model import KIND
    from sv_planning.learn.train import RECIPES
    from sv_planning.planning.factories import METRICS, PLANNERS

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    choices = {a.dest: a.choices for a in sub.choices["plan"]._actions if a.choices}
    assert list(choices["planner"]) == list(PLANNERS)
    assert list(choices["metric"]) == list(METRICS)
    recipes = {a.dest: a.choices for a in sub.choices["train"]._actions if a.choices}
    assert list(recipes["recipe"]) == [*RECIPES, KIND]  # the embedding's recipe is its own


def test_plan_help_names_every_built_in_scene():
    # like the choices above, the scene list in --scene's help is literal text
    from sv_planning.cli import build_parser
    from sv_planning.planning.generators import ARM_SCENES, BODY_SCENES, PICK_SCENES

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    text = next(a.help for a in sub.choices["plan"]._actions if a.dest == "scene")
    arms, body = text.split("(arms: ")[1].rstrip(")").split("; lshape: ")
    assert arms.split(", ") == list(ARM_SCENES + PICK_SCENES)
    assert body.split(", ") == list(BODY_SCENES)
