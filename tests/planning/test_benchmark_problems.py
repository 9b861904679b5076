"""`sv-planning benchmark` reads every problem first, keeps what finished, and resumes."""

import json
import sqlite3

import numpy as np
import pytest
import yaml

import sv_planning.benchmarking as bm
import sv_planning.benchmarking.task as task_mod
from sv_planning import load_robot
from sv_planning.cli import main
from sv_planning.errors import ConfigurationError, PlanningError, SceneError
from sv_planning.planning import generate_problem, write_request, write_scene
from sv_planning.planning.collision import CollisionChecker
from sv_planning.robots.robot import CLAMP_TOLERANCE, BoundsWarning

QUICK = dict(planners=("rrtconnect",), metrics=("euclidean",), time_limit=1.0, runs=1,
             references=())  # fmt: skip


def _bench(scenes, out, **changes):
    """`run_benchmark` of QUICK's settings with `changes`, on the L-shape, without progress."""
    settings = bm.BenchmarkSettings(scenes=tuple(scenes), **(QUICK | changes))
    return bm.run_benchmark("lshape", settings, out=out, progress=False)


@pytest.fixture(scope="module")
def robot():
    return load_robot("lshape")


def _colliding(robot, scene) -> np.ndarray:
    checker = CollisionChecker(robot, scene)
    rng = np.random.default_rng(0)
    for _ in range(10_000):
        q = robot.lower + (robot.upper - robot.lower) * rng.random(robot.dof)
        if not checker.is_valid(q):
            return q
    raise AssertionError("no colliding configuration found")


@pytest.fixture()
def folder(tmp_path, robot):
    """Three MotionBenchMaker-style problems: nearly in bounds, out of bounds, in collision."""
    folder = tmp_path / "problems"
    folder.mkdir()
    for k in range(3):
        p = generate_problem(robot, "window", seed=k)
        start, goal = p.start.copy(), p.goal.copy()
        if k == 0:  # a start rounded just past the yaw limit: moved onto it
            start[3] = robot.upper[3] + 0.5 * CLAMP_TOLERANCE
        elif k == 1:  # a goal 0.03 beyond the pitch limit: refused
            goal[4] = robot.lower[4] - 0.03
        else:
            start = _colliding(robot, p.scene)
        write_scene(p.scene, folder / f"scene{k + 1:04d}.yaml")
        path = folder / f"request{k + 1:04d}.yaml"
        clip = lambda q: np.clip(q, robot.lower, robot.upper)  # noqa: E731
        write_request(robot, clip(start), clip(goal), path)  # it checks the bounds itself,
        data = yaml.safe_load(path.read_text())  # so the raw numbers go in by hand
        data["start_state"]["joint_state"]["position"] = start.tolist()
        for c, v in zip(data["goal_constraints"][0]["joint_constraints"], goal):
            c["position"] = float(v)
        path.write_text(yaml.safe_dump(data))
    return folder


def test_problems_are_read_and_checked_before_anything_runs(robot, folder):
    with pytest.warns(BoundsWarning, match=robot.joint_names[3]):
        good, bad = bm.read_problems(robot, [str(folder)])
    assert [g.name for g in good] == ["problems0001"]
    assert good[0].problem.start[3] == robot.upper[3]  # moved onto the limit
    assert [b.source for b in bad] == [str(folder / "scene0002.yaml"),
                                       str(folder / "scene0003.yaml")]  # fmt: skip
    assert f"is outside the bounds of {robot.joint_names[4]}" in bad[0].reason
    assert "the start is in collision" in bad[1].reason


def test_one_bad_problem_stops_the_benchmark_before_any_planning(robot, folder, tmp_path):
    out = tmp_path / "bench"
    with pytest.raises(PlanningError) as err, pytest.warns(BoundsWarning):
        _bench([str(folder)], out)
    message = str(err.value)
    assert "2 of 3 problem(s) refused, nothing was planned" in message
    assert "scene0002.yaml" in message and "scene0003.yaml" in message
    assert not out.exists()


def test_skip_invalid_runs_the_rest_and_records_the_refused(robot, folder, tmp_path, capsys):
    out = tmp_path / "bench"
    args = ["benchmark", "--robot", "lshape", "--scenes", str(folder), "--planners",
            "rrtconnect", "--metrics", "euclidean", "--runs", "1", "--time", "1", "--out",
            str(out), "--quiet", "--no-reference", "--skip-invalid", "--json"]  # fmt: skip
    with pytest.warns(BoundsWarning):
        assert main(args) == 0
    printed = capsys.readouterr().out
    result = json.loads(printed.strip().splitlines()[-1])
    assert [s["problem"] for s in result["skipped"]] == [str(folder / "scene0002.yaml"),
                                                         str(folder / "scene0003.yaml")]  # fmt: skip
    assert "skipped: 2 problem(s) refused" in printed
    listed = json.loads((out / "skipped.json").read_text())
    assert [s["source"] for s in listed] == [s["problem"] for s in result["skipped"]]
    con = sqlite3.connect(out / "lshape.db")
    assert con.execute("select count(*) from runs").fetchone()[0] == 1
    assert [p.name for p in sorted(out.glob("*.log"))] == ["lshape-problems0001.log"]


def test_an_unknown_scene_is_refused_outright(robot):
    with pytest.raises(SceneError, match="neither a problem folder nor a scene"):
        bm.read_problems(robot, ["windw"])


def test_a_failure_half_way_keeps_what_finished_and_a_rerun_resumes(tmp_path, monkeypatch):
    out = tmp_path / "bench"
    real = task_mod.benchmark_problem
    ran, fail = [], {"window-1"}

    def second_fails(item, *args):
        ran.append(item.name)
        if item.name in fail:
            raise RuntimeError("the machine went away")
        return real(item, *args)

    monkeypatch.setattr(task_mod, "benchmark_problem", second_fails)
    with pytest.raises(RuntimeError, match="went away"):
        _bench(["window"], out, problems=3)
    assert [p.name for p in out.glob("*.log")] == ["lshape-window-0.log"]
    assert not list(out.glob("*.partial"))
    con = sqlite3.connect(out / "lshape.db")  # the database of what finished
    assert con.execute("select count(*) from runs").fetchone()[0] == 1
    con.close()
    first = (out / "lshape-window-0.log").read_bytes()

    ran.clear()
    fail.clear()
    run = _bench(["window"], out, problems=3)
    assert run.resumed == ["window-0"] and ran == ["window-1", "window-2"]
    assert (out / "lshape-window-0.log").read_bytes() == first
    con = sqlite3.connect(run.database)
    names = {r[0] for r in con.execute("select name from experiments")}
    assert names == {"lshape-window-0", "lshape-window-1", "lshape-window-2"}
    assert con.execute("select count(*) from runs").fetchone()[0] == 3


def test_a_folder_made_with_other_settings_is_refused_and_kept(tmp_path):
    out = tmp_path / "bench"
    _bench(["window"], out)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    with pytest.raises(PlanningError, match=r"other settings \(runs: 1 there, 2 now\)"):
        _bench(["window"], out, runs=2)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


@pytest.mark.parametrize(
    "change, message",
    [
        (dict(time_limit=0.0), "time limit must be a positive number"),
        (dict(time_limit=float("nan")), "time limit must be a positive number"),
        (dict(runs=0), "runs must be a positive integer"),
        (dict(workspace_resolution=-1.0), "workspace resolution must be a positive number"),
    ],
)
def test_bad_settings_are_refused_before_the_folder_is_touched(tmp_path, change, message):
    out = tmp_path / "bench"
    with pytest.raises(PlanningError, match=message):
        _bench(["window"], out, **change)
    assert not out.exists()


def test_clamping_stops_at_the_tolerance(robot):
    q = (robot.lower + robot.upper) / 2
    q[0] = robot.upper[0] + 0.9 * CLAMP_TOLERANCE
    with pytest.warns(BoundsWarning, match=f"{robot.joint_names[0]} = .* moved onto the limit"):
        moved = robot.clamp_configuration(q, "start")
    assert moved[0] == robot.upper[0] and q[0] > robot.upper[0]  # the caller's array is kept
    q[0] = robot.upper[0] + 1.1 * CLAMP_TOLERANCE
    with pytest.raises(
        ConfigurationError, match=f"start.* outside the bounds of {robot.joint_names[0]}"
    ):
        robot.clamp_configuration(q, "start")


def test_a_folder_made_for_changed_robot_files_is_refused(tmp_path):
    out = tmp_path / "bench"
    _bench(["window"], out)
    settings = json.loads((out / "benchmark.json").read_text())
    assert settings["robot"]["name"] == "lshape" and len(settings["robot"]["sha256"]) == 64
    settings["robot"]["sha256"] = "0" * 64  # as if the robot's files had changed since
    (out / "benchmark.json").write_text(json.dumps(settings))
    with pytest.raises(PlanningError, match="other settings \\(robot: "):
        _bench(["window"], out)
