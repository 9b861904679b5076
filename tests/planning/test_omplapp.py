"""OMPL.app problems in and out: mesh worlds, .cfg problems, .path files, plan --problem.

The CI tests write their own files: a bar-shaped body and a wall with a window it passes
only turned along the passage, as Collada files (Z-up, as OMPL.app's are), a cfg and a
path whose numbers are in OMPL.app's frame (Assimp's Y-up: ``(x, y, z) -> (x, z, -y)``),
computed here without the module's conversions: the problem is designed in the files'
Z-up frame (``WAYPOINTS``), and a cfg's robot plans in OMPL.app's. With ``SV_PLANNING_OMPLAPP`` naming the
``resources/3D`` folder of ompl/omplapp, every problem that ships a ``.path`` is checked.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest

from sv_planning import load_robot
from sv_planning.benchmarking import read_problems
from sv_planning.cli import main
from sv_planning.errors import SceneError
from sv_planning.planning import CollisionChecker, Mesh, Pose, Scene, make_setup
from sv_planning.planning.omplapp import (
    ProblemFileError,
    check_path,
    read_cfg,
    read_path,
    unwrap_angles,
    write_path,
)

#: OMPL.app's (Assimp's Y-up) coordinates of our (Z-up) point
M = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
#: the files' (Z-up) frame: the robot's position box, asymmetric so that a wrong turn shows
LOWER, UPPER = np.array([-3.0, -2.0, -1.0]), np.array([3.0, 2.5, 1.5])
#: the bar's half sides (along its x, y, z) and the window's half side in the wall x = 0
BAR, WINDOW, WALL = (0.7, 0.15, 0.15), 0.6, 0.1
#: a path in the files' frame: turn along the passage, through the window, turn back
WAYPOINTS = np.array(
    [
        [-2.0, 0.0, 0.0, math.pi / 2, 0.0, 0.0],
        [-2.0, 0.0, 0.0, 0.0, 0.1, 0.3],
        [2.0, 0.1, 0.0, 0.0, -0.1, 0.3],
        [2.0, 0.0, 0.0, math.pi / 2, 0.0, 0.0],
    ]
)


def _box(lo, hi):
    """Vertices (8, 3) and outward triangles (12, 3) of the box [lo, hi]."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    v = np.array([[(hi if (k >> b) & 1 else lo)[b] for b in range(3)] for k in range(8)])
    t = [[0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4],
         [2, 6, 3], [3, 6, 7], [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5]]  # fmt: skip
    return v, np.array(t)


def write_dae(path: Path, boxes) -> Path:
    """A Z-up Collada file of the boxes ``[(lo, hi), ...]``, one geometry, one node."""
    vs, ts = [], []
    for lo, hi in boxes:
        v, t = _box(lo, hi)
        ts.append(t + 8 * len(vs))
        vs.append(v)
    v, t = np.concatenate(vs), np.concatenate(ts)
    floats = " ".join(f"{x:.9g}" for x in v.ravel())
    corners = " ".join(str(i) for i in t.ravel())
    path.write_text(f"""<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit meter="1" name="meter"/><up_axis>Z_UP</up_axis></asset>
  <library_geometries><geometry id="g"><mesh>
    <source id="pos"><float_array id="pos-a" count="{v.size}">{floats}</float_array>
      <technique_common><accessor source="#pos-a" count="{len(v)}" stride="3">
        <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
      </accessor></technique_common></source>
    <vertices id="vtx"><input semantic="POSITION" source="#pos"/></vertices>
    <triangles count="{len(t)}"><input semantic="VERTEX" source="#vtx" offset="0"/>
      <p>{corners}</p></triangles>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="scene"><node id="n" name="n">
    <instance_geometry url="#g"/></node></visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#scene"/></scene>
</COLLADA>
""")
    return path


def _rotation(yaw, pitch, roll):
    """R = Rz(yaw) Ry(pitch) Rx(roll), written out."""
    cz, sz, cy, sy, cx, sx = (f(a) for a in (yaw, pitch, roll) for f in (math.cos, math.sin))
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    return rz @ ry @ rx


def _omplapp_state(q):
    """OMPL.app's position and (unit) rotation of our configuration ``q``."""
    return M @ q[:3], M @ _rotation(*q[3:]) @ M.T


def _assert_states(q, expected_z):
    """``q`` (OMPL.app's frame) places the body as ``expected_z`` (the files' frame) does."""
    for row, z in zip(np.atleast_2d(q), np.atleast_2d(expected_z)):
        position, rotation = _omplapp_state(z)
        np.testing.assert_allclose(row[:3], position, atol=1e-9)
        np.testing.assert_allclose(_rotation(*row[3:]), rotation, atol=1e-9)


def _axis_angle(rotation):
    aa = pin.AngleAxis(rotation)
    return float(aa.angle), np.asarray(aa.axis)


def write_problem(folder: Path, time_limit="7.5", run_count="3", **overrides) -> Path:
    """The bar, the wall and a cfg of WAYPOINTS' ends (OMPL.app's numbers) in ``folder``."""
    write_dae(folder / "bar_robot.dae", [(-np.array(BAR), np.array(BAR))])
    w, s, big = WALL, WINDOW, 3.0
    write_dae(folder / "wall_env.dae", [
        ((-w, -big, s), (w, big, big)), ((-w, -big, -big), (w, big, -s)),
        ((-w, -big, -s), (w, -s, s)), ((-w, s, -s), (w, big, s)),
    ])  # fmt: skip
    corners = M @ np.array([LOWER, UPPER]).T
    lo, hi = corners.min(axis=1), corners.max(axis=1)
    keys = {"name": "window", "robot": "bar_robot.dae", "world": "wall_env.dae"}
    for which, q in (("start", WAYPOINTS[0]), ("goal", WAYPOINTS[-1])):
        position, rotation = _omplapp_state(q)
        theta, axis = _axis_angle(rotation)
        for c, v in zip("xyz", position):
            keys[f"{which}.{c}"] = repr(float(v))
        keys[f"{which}.theta"] = repr(theta)
        for c, v in zip("xyz", axis):
            keys[f"{which}.axis.{c}"] = repr(float(v))
    for c, a, b in zip("xyz", lo, hi):
        keys[f"volume.min.{c}"], keys[f"volume.max.{c}"] = repr(float(a)), repr(float(b))
    keys.update(overrides)
    lines = ["[problem]"] + [f"{k} = {v}" for k, v in keys.items() if v is not None]
    lines += ["", "[benchmark]", f"time_limit={time_limit}", "mem_limit=1000.0",
              f"run_count={run_count}", "", "[planner]", "rrt="]  # fmt: skip
    cfg = folder / "window.cfg"
    cfg.write_text("\n".join(lines) + "\n")
    return cfg


def write_omplapp_path(path: Path, configurations) -> Path:
    """A .path of our configurations, in OMPL.app's numbers, computed here."""
    rows = []
    for q in configurations:
        position, rotation = _omplapp_state(q)
        quat = pin.Quaternion(rotation)
        rows.append(" ".join(f"{v:.12g}" for v in (*position, quat.x, quat.y, quat.z, quat.w)))
    path.write_text("\n".join(rows) + "\n")
    return path


@pytest.fixture
def problem_dir(tmp_path):
    write_problem(tmp_path)
    return tmp_path


def test_read_cfg_reads_the_problem_in_omplapps_frame(problem_dir):
    cfg = read_cfg(problem_dir / "window.cfg")
    assert cfg.name == "window" and cfg.time_limit == 7.5 and cfg.run_count == 3
    _assert_states(cfg.problem.start, WAYPOINTS[0])
    _assert_states(cfg.problem.goal, WAYPOINTS[-1])
    corners = M @ np.array([LOWER, UPPER]).T
    np.testing.assert_allclose(cfg.robot.lower[:3], corners.min(axis=1))
    np.testing.assert_allclose(cfg.robot.upper[:3], corners.max(axis=1))
    (world,) = cfg.problem.scene.obstacles
    assert isinstance(world, Mesh) and len(world.triangles) == 48
    checker = CollisionChecker(cfg.robot, cfg.problem.scene)
    assert checker.is_valid(cfg.problem.start) and checker.is_valid(cfg.problem.goal)
    assert cfg.workspace_resolution() == pytest.approx(0.01 * np.linalg.norm(UPPER - LOWER))


def test_a_path_through_the_window_is_valid_at_the_validators_resolution(problem_dir):
    cfg = read_cfg(problem_dir / "window.cfg")
    path = write_omplapp_path(problem_dir / "window.path", WAYPOINTS)
    q = read_path(path, cfg.robot)
    _assert_states(q, WAYPOINTS)
    assert np.abs(np.diff(q[:, 3:], axis=0)).max() <= math.pi / 2 + 1e-9  # no wrap
    ss = make_setup(cfg.robot, cfg.problem, workspace_resolution=cfg.workspace_resolution())
    dense = ss.interpolated(q)
    assert len(dense) > 20 and ss.checker.valid(dense).all()
    for a, b in zip(q[:-1], q[1:]):
        assert ss.motion_validator.motion_valid(a, b)
    report = check_path(ss, q)
    assert report.valid and report.states == 4 and report.motions == 3
    assert not report.invalid_states and not report.invalid_motions
    # the checker is not blind: the bar across the passage hits the wall
    across = np.array([q[0], q[-1]])
    assert not ss.motion_validator.motion_valid(*across)
    assert not check_path(ss, across).valid


def test_write_path_writes_omplapp_numbers_and_reads_back(problem_dir):
    cfg = read_cfg(problem_dir / "window.cfg")
    q = read_path(write_omplapp_path(problem_dir / "in.path", WAYPOINTS), cfg.robot)
    z_up = load_robot(problem_dir / "bar_robot.dae", position_bounds=(LOWER, UPPER))
    # a cfg's robot is in OMPL.app's frame; a Z-up body's states are turned in and out
    for robot, configurations in ((cfg.robot, q), (z_up, WAYPOINTS)):
        out = write_path(problem_dir / "out.path", robot, configurations)
        rows = np.loadtxt(out)
        assert rows.shape == (4, 7)
        for row, z in zip(rows, WAYPOINTS):
            position, rotation = _omplapp_state(z)
            np.testing.assert_allclose(row[:3], position, atol=1e-12)
            np.testing.assert_allclose(np.linalg.norm(row[3:]), 1.0)
            assert row[6] >= 0
            np.testing.assert_allclose(pin.Quaternion(row[6], *row[3:6]).matrix(), rotation,
                                       atol=1e-12)  # fmt: skip
        np.testing.assert_allclose(read_path(out, robot), configurations, atol=1e-9)


def test_unwrapping_keeps_consecutive_states_near():
    # pitch through π in one triple is (yaw + π, π - pitch, roll + π) in the other
    pitches = np.linspace(2.8, 3.5, 8)
    wrapped = np.array([[0.2, (p + np.pi) % (2 * np.pi) - np.pi, 0.1] for p in pitches])
    out = unwrap_angles(wrapped, -np.pi * np.ones(3), np.pi * np.ones(3))
    assert np.abs(np.diff(out, axis=0)).max() < 0.2
    for a, b in zip(wrapped, out):
        np.testing.assert_allclose(_rotation(*a), _rotation(*b), atol=1e-12)


@pytest.mark.parametrize(
    ("override", "expected"),
    [
        ({"start.x": "left"}, r"line \d+: \[problem\] start.x must be a finite number"),
        ({"goal.theta": None}, r"\[problem\] has no 'goal.theta'"),
        ({"world": "missing_env.dae"}, r"line \d+: \[problem\] world: the world mesh .*"
                                       r"missing_env.dae is not there"),  # fmt: skip
        ({"start.x": "99"}, r"line \d+: \[problem\] start.x: 99 lies outside the volume"),
        ({"volume.max.y": "-5"}, r"\[problem\] volume.max.y: must exceed volume.min.y"),
    ],
)
def test_read_cfg_refuses_a_malformed_file_naming_file_key_and_line(problem_dir, override,
                                                                    expected):  # fmt: skip
    cfg = write_problem(problem_dir, **override)
    with pytest.raises(ProblemFileError, match=expected) as info:
        read_cfg(cfg)
    assert str(cfg) in str(info.value)


def test_read_cfg_refuses_repeated_keys_and_a_missing_file(problem_dir):
    cfg = problem_dir / "window.cfg"
    cfg.write_text(cfg.read_text().replace("rrt=", "rrt=\nrrt=") + "\n")
    assert read_cfg(cfg).time_limit == 7.5  # a planner named twice is OMPL.app's business
    cfg.write_text(cfg.read_text().replace("[benchmark]", "[benchmark]\ntime_limit=2"))
    with pytest.raises(ProblemFileError, match=r"line \d+: \[benchmark\] 'time_limit' given twice"):
        read_cfg(cfg)
    with pytest.raises(ProblemFileError, match="problem file not found"):
        read_cfg(problem_dir / "nowhere.cfg")
    write_problem(problem_dir, time_limit="-1")
    with pytest.raises(ProblemFileError, match=r"\[benchmark\] time_limit: must be a positive number"):
        read_cfg(cfg)


def test_read_path_refuses_a_malformed_line(problem_dir):
    cfg = read_cfg(problem_dir / "window.cfg")
    path = write_omplapp_path(problem_dir / "bad.path", WAYPOINTS)
    lines = path.read_text().splitlines()
    lines[2] = "1 2 3 0 0 0"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ProblemFileError, match=r"bad.path, line 3: expected 7 finite numbers"):
        read_path(path, cfg.robot)
    path.write_text("1 2 3 0 0 0 0\n")
    with pytest.raises(ProblemFileError, match="line 1: the quaternion .* is zero"):
        read_path(path, cfg.robot)


def test_a_mesh_obstacle_is_checked_as_its_bvh_never_valid_where_exact_collides(problem_dir):
    cfg = read_cfg(problem_dir / "window.cfg")
    robot, scene = cfg.robot, cfg.problem.scene
    assert type(scene.obstacles[0].coal_shape()).__name__ == "BVHModelOBBRSS"
    q = robot.sample_uniform(300, np.random.default_rng(0))
    default = CollisionChecker(robot, scene).valid(q)
    exact = CollisionChecker(robot, scene, exact=True).valid(q)
    assert 0 < default.sum() < len(q)
    assert not (default & ~exact).any()
    # the same wall as an obstacle of a scene, moved away: nothing collides
    moved = Mesh("wall", Pose((50.0, 0.0, 0.0)), vertices=scene.obstacles[0].vertices,
                 triangles=scene.obstacles[0].triangles)  # fmt: skip
    assert CollisionChecker(robot, Scene((moved,))).valid(q[np.abs(q[:, 0]) < 2]).all()


def test_mesh_refuses_bad_arrays():
    with pytest.raises(SceneError, match="triangles index vertices 0..2"):
        Mesh("m", vertices=np.eye(3), triangles=[[0, 1, 3]])
    with pytest.raises(SceneError, match=r"vertices must be a non-empty \(n, 3\) array"):
        Mesh("m", vertices=np.zeros((0, 3)), triangles=[[0, 1, 2]])


def test_plan_problem_plans_the_cfg_and_saves_the_path(problem_dir, capsys, by_count):
    cfg = problem_dir / "window.cfg"
    saved = problem_dir / "solution.path"
    rc = main(["plan", "--problem", str(cfg), "--planner", "rrtconnect", "--seed", "0",
               "--save-path", str(saved), "--json"])  # fmt: skip
    assert rc == 0
    out = capsys.readouterr().out
    assert "time limit 7.5 s" in out  # the cfg's time limit
    result = json.loads(out.strip().splitlines()[-1])
    assert result["solved"] and result["exact"] and result["metric"] == "euclidean"
    problem = read_cfg(cfg)
    q = read_path(saved, problem.robot)
    assert len(q) == result["save_path_states"] >= result["waypoints"]
    _assert_states(q[0], WAYPOINTS[0])
    _assert_states(q[-1], WAYPOINTS[-1])
    ss = make_setup(problem.robot, problem.problem,
                    workspace_resolution=problem.workspace_resolution())  # fmt: skip
    assert ss.checker.valid(q).all()
    # interpolated at the validator's resolution: each motion is one checked step
    assert all(ss.segment_count(a, b) == 1 for a, b in zip(q[:-1], q[1:]))


def test_plan_problem_refuses_robot_options(problem_dir, capsys):
    args = ["plan", "--problem", str(problem_dir / "window.cfg"), "--robot", "lshape"]
    assert main(args) == 2
    assert "--problem names its robot, start and goal: drop --robot" in capsys.readouterr().err


def test_save_path_needs_a_rigid_body(capsys):
    args = ["plan", "--robot", "iiwa14", "--scene", "table", "--save-path", "x.path"]
    assert main(args) == 2
    assert "--save-path writes OMPL.app's .path of a rigid body" in capsys.readouterr().err


def test_read_problems_reads_a_cfg_for_its_robot(problem_dir):
    cfg = read_cfg(problem_dir / "window.cfg")
    good, bad = read_problems(cfg.robot, [str(problem_dir / "window.cfg")])
    assert not bad and len(good) == 1
    item = good[0]
    assert item.scene == "window" and item.key == "window" and item.time_limit == 7.5
    np.testing.assert_allclose(item.problem.start, cfg.problem.start)
    good, bad = read_problems(load_robot("lshape"), [str(problem_dir / "window.cfg")])
    assert not good and "is not the benchmark's lshape" in bad[0].reason


# ---- on the developer's machine: OMPL.app's own problems ---------------------------------

OMPLAPP = os.environ.get("SV_PLANNING_OMPLAPP")
SHIPPED = sorted(Path(OMPLAPP).glob("*.path")) if OMPLAPP else []


@pytest.mark.skipif(not OMPLAPP, reason="SV_PLANNING_OMPLAPP names no OMPL.app resources/3D")
@pytest.mark.parametrize("path", SHIPPED or [None], ids=[p.stem for p in SHIPPED] or ["none"])
def test_omplapp_paths_are_valid_under_our_checker(path):
    cfg_file = path.with_suffix(".cfg")
    try:
        cfg = read_cfg(cfg_file)
    except ProblemFileError as exc:
        if "is not there" in str(exc):
            pytest.skip(f"{cfg_file.name}: {exc}")
        raise
    q = read_path(path, cfg.robot)
    ss = make_setup(cfg.robot, cfg.problem, workspace_resolution=cfg.workspace_resolution())
    report = check_path(ss, q)
    print(f"{path.stem}: {report}")
    assert not report.invalid_states, f"{path.stem}: states in collision {report.invalid_states}"
    assert report.valid, f"{path.stem}: {report}"


def test_benchmark_takes_cfg_scenes_their_robot_and_time_limit(problem_dir, monkeypatch,
                                                               capsys):  # fmt: skip
    import sv_planning.benchmarking as bm

    seen = {}

    def fake_run_benchmark(robot, settings, **kwargs):
        seen.update(robot=robot, settings=settings)
        return SimpleNamespace(database=str(problem_dir / "none.db"), failed=[], skipped=[],
                               resumed=[], workers=1)  # fmt: skip

    monkeypatch.setattr(bm, "run_benchmark", fake_run_benchmark)
    cfg = str(problem_dir / "window.cfg")
    args = ["benchmark", "--scenes", cfg, "--planners", "rrtconnect", "--metrics", "euclidean",
            "--runs", "1", "--out", str(problem_dir / "bench"), "--quiet"]  # fmt: skip
    assert main(args) == 1  # nothing ran: the stand-in wrote no database
    assert seen["robot"].name == "bar_robot" and seen["settings"].time_limit == 7.5
    assert seen["settings"].scenes == (cfg,)
    assert main(args + ["--time", "2"]) == 1 and seen["settings"].time_limit == 2.0
    (problem_dir / "other").mkdir()
    other = write_problem(problem_dir / "other", time_limit="9")
    rc = main(["benchmark", "--scenes", cfg, str(other), "--out", str(problem_dir / "b2"),
               "--quiet"])  # fmt: skip
    assert rc == 2
    assert "the .cfg scenes give different time limits" in capsys.readouterr().err


def test_a_mesh_is_equal_only_to_itself_and_pickles_without_its_bvh(problem_dir):
    import pickle

    world = read_cfg(problem_dir / "window.cfg").problem.scene.obstacles[0]
    world.coal_shape()
    twin = Mesh(world.name, world.pose, vertices=world.vertices, triangles=world.triangles)
    assert world == world and world != twin and len({world, twin}) == 2
    back = pickle.loads(pickle.dumps(world))
    np.testing.assert_array_equal(back.vertices, world.vertices)
    assert back.coal_shape().num_tris == len(world.triangles)


def test_benchmark_of_a_cfg_runs_without_a_network_and_with_kpiece(problem_dir, capsys,
                                                                   by_count):  # fmt: skip
    """A body from a mesh ships no SV′ network: Euclidean and SE(3) distance still run, beside
    OMPL's KPIECE1 and RRT-Connect, and the runs record no path SV′; a metric that needs a
    network is refused, naming it."""
    import json
    import sqlite3

    cfg = str(problem_dir / "window.cfg")
    out = problem_dir / "bench"
    args = ["benchmark", "--scenes", cfg, "--planners", "rrtconnect", "--metrics",
            "euclidean,se3", "--references", "kpiece1,rrtconnect", "--runs", "2", "--time",
            "1", "--out", str(out), "--quiet", "--json"]  # fmt: skip
    assert main(args) == 0
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    planners = {r["planner"] for r in result["summary"]}
    assert planners == {"RRTConnect[euclidean]", "RRTConnect[se3]", "KPIECE1", "RRTConnect"}
    ours = [r for r in result["summary"] if "[" in r["planner"]]
    assert all(r["runs"] == 2 and r["solved"] == 2 for r in ours)
    assert all("path_sv" not in r for r in result["summary"])
    with sqlite3.connect(out / "bar_robot.db") as db:
        assert db.execute("select count(*) from runs").fetchone()[0] == 8
    rc = main(["benchmark", "--scenes", cfg, "--planners", "rrt", "--metrics", "sv",
               "--out", str(problem_dir / "b3"), "--quiet"])  # fmt: skip
    assert rc == 2 and "fast1" in capsys.readouterr().err


def test_benchmark_of_cfgs_defaults_to_se3_euclidean_kpiece_and_the_cfgs_resolution(
    problem_dir, capsys, by_count
):
    import json

    from sv_planning.planning import read_cfg

    cfg = str(problem_dir / "window.cfg")
    out = problem_dir / "bench-defaults"
    args = ["benchmark", "--scenes", cfg, "--planners", "rrt", "--runs", "1",
            "--out", str(out), "--json"]  # fmt: skip
    assert main(args) == 0
    printed = capsys.readouterr().out
    result = json.loads(printed.strip().splitlines()[-1])
    assert {r["planner"] for r in result["summary"]} == {
        "RRT[se3]", "RRT[euclidean]", "PRM", "RRTConnect", "KPIECE1"
    }
    delta = read_cfg(cfg).workspace_resolution()
    assert f"every {delta:g} units of displacement" in printed and "no SV′ network" in printed
    recorded = json.loads((out / "benchmark.json").read_text())
    assert recorded["workspace_resolution"] == pytest.approx(delta)
