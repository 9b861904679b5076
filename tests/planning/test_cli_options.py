"""Options of `plan` and `benchmark` that no other test reaches, each checked by its effect."""

import json
import sqlite3

import numpy as np
import pytest

import sv_planning.planning as planning
from sv_planning import load_pretrained
from sv_planning.cli import main
from sv_planning.planning import generate_problem, path_sv, write_request


def _last_json(capsys):
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


@pytest.fixture
def setups(monkeypatch):
    """Every setup `plan` makes, with the start and goal it was given."""
    made = []
    real = planning.make_setup

    def recording(robot, scene=None, **kw):
        ss = real(robot, scene, **kw)
        made.append((ss, kw.get("start"), kw.get("goal")))
        return ss

    monkeypatch.setattr(planning, "make_setup", recording)
    return made


def test_plan_request_with_a_built_in_scene_replaces_its_query(lshape, tmp_path, capsys,
                                                              setups, by_count):  # fmt: skip
    problem = generate_problem(lshape, "window", seed=0)
    start = problem.start
    goal = start + np.array([0.1, -0.05, 0.0, 0.2, 0.0, 0.0])  # a short, free motion
    request = write_request(lshape, start, goal, tmp_path / "request.yaml")
    base = ["plan", "--robot", "lshape", "--scene", "window", "--planner", "rrtconnect",
            "--metric", "sv", "--quiet", "--json"]  # fmt: skip
    assert main([*base, "--request", str(request)]) == 0
    result = _last_json(capsys)
    ss, given_start, given_goal = setups[-1]
    np.testing.assert_allclose([given_start, given_goal], [start, goal], atol=1e-9)
    path = ss.solution()
    assert result["exact"] and result["waypoints"] == len(path)
    np.testing.assert_allclose([path[0], path[-1]], [start, goal], atol=1e-9)
    # the scene is still the built-in window: its obstacles, not the file's
    assert result["scene"] == problem.scene.name and len(ss.checker.scene) == len(problem.scene)
    # --metric sv without --model: the path's SV′ is that of the favoured network, fast1
    assert result["model"] == "fast1"
    assert result["path_sv"] == pytest.approx(path_sv(load_pretrained(lshape, "fast1"), path))
    # without --request, the generated query
    assert main(base) == 0
    _, given_start, given_goal = setups[-1]
    np.testing.assert_allclose([given_start, given_goal], [problem.start, problem.goal])


def test_plan_metric_sv_without_model_under_paper_takes_the_default_network(lshape, capsys,
                                                                             setups, by_count):  # fmt: skip
    args = ["plan", "--robot", "lshape", "--scene", "window", "--planner", "rrtconnect",
            "--metric", "sv", "--paper", "--quiet", "--json"]  # fmt: skip
    assert main(args) == 0
    result = _last_json(capsys)
    path = setups[-1][0].solution()
    assert result["model"] == "default" and result["planner"] == "RRTConnect[sv]"
    assert result["path_sv"] == pytest.approx(path_sv(load_pretrained(lshape, "default"), path))
    assert result["path_sv"] != pytest.approx(path_sv(load_pretrained(lshape, "fast1"), path))


def test_benchmark_seed_picks_the_generated_problems(tmp_path, capsys, by_count):
    def problem_seeds(seed, folder):
        out = tmp_path / folder
        args = ["benchmark", "--robot", "lshape", "--scenes", "window", "--planners",
                "rrtconnect", "--metrics", "euclidean", "--runs", "1", "--problems", "2",
                "--time", "5", "--out", str(out), "--quiet", "--no-reference", "--seed",
                str(seed), "--json"]  # fmt: skip
        assert main(args) == 0
        capsys.readouterr()
        con = sqlite3.connect(out / "lshape.db")
        seeds = sorted(int(s) for (s,) in con.execute("select problem_seed from experiments"))
        samplers = [s for (s,) in con.execute("select sampler_seed from runs order by id")]
        con.close()
        return seeds, samplers

    seeds5, samplers5 = problem_seeds(5, "five")
    assert seeds5 == [5, 6]  # --seed, --seed + 1
    again, samplers_again = problem_seeds(5, "again")
    assert again == seeds5 and samplers_again == samplers5
    seeds9, samplers9 = problem_seeds(9, "nine")
    assert seeds9 == [9, 10] and set(samplers9).isdisjoint(samplers5)
