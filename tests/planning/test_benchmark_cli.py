import json
import sqlite3

import numpy as np
import pytest

from sv_planning.cli import main


def test_benchmark_writes_logs_database_and_summary(tmp_path, capsys, by_count):
    out = tmp_path / "bench"
    code = main(
        [
            "benchmark",
            "--robot",
            "lshape",
            "--scenes",
            "window",
            "--planners",
            "rrtconnect",
            "--metrics",
            "sv,euclidean",
            "--runs",
            "2",
            "--time",
            "2",
            "--out",
            str(out),
            "--quiet",
            "--json",
        ]
    )
    assert code == 0
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    planners = {r["planner"] for r in result["summary"]}
    assert planners == {"RRTConnect[sv]", "RRTConnect[euclidean]", "PRM", "RRTConnect"}
    assert all(r["runs"] == 2 for r in result["summary"])
    ours = [r for r in result["summary"] if "[" in r["planner"] and r["solved"]]
    assert ours and all(r["checks_per_solved"] > 0 and r["path_sv"] > 0 for r in ours)
    assert (out / "lshape-window.log").exists() and (out / "lshape_time.png").exists()

    con = sqlite3.connect(out / "lshape.db")
    params = {r[0] for r in con.execute("select * from experiments").description}
    assert "scene" in params and "robot" in params
    assert con.execute("select count(*) from runs").fetchone()[0] == 8
    # the configuration docs/results.md favours is the default: fast1, the workspace validator
    assert con.execute("select motion_validator, sv_model from experiments").fetchone() == (
        "workspace 0.07 m",
        "fast1",
    )
    # common random numbers: run r of each metric's planner draws from the same seed
    seeds: dict = {}
    query = "select p.name, r.sampler_seed from runs r join plannerConfigs p on r.plannerid = p.id"
    for name, seed in con.execute(query + " order by r.id"):
        seeds.setdefault(name, []).append(seed)
    sv, eu = seeds["geometric_RRTConnect[sv]"], seeds["geometric_RRTConnect[euclidean]"]
    assert sv == eu and len(set(sv)) == 2 and None not in sv
    assert sorted(by_count) == ["RRTConnect[euclidean]"] * 2 + ["RRTConnect[sv]"] * 2


def test_paper_runs_the_papers_configuration(tmp_path, capsys):
    out = tmp_path / "bench"
    args = ["benchmark", "--robot", "lshape", "--scenes", "window", "--planners", "rrt",
            "--runs", "1", "--time", "1", "--out", str(out), "--quiet", "--no-reference",
            "--paper", "--json"]  # fmt: skip
    assert main(args) == 0
    rows = json.loads(capsys.readouterr().out.strip().splitlines()[-1])["summary"]
    assert {r["planner"] for r in rows} == {"RRT[sv]", "RRT[euclidean]"}
    con = sqlite3.connect(out / "lshape.db")
    assert con.execute("select motion_validator, sv_model from experiments").fetchone() == (
        "C-space 0.005",
        "default",
    )
    args = args[:-2] + ["--ompl-validator", "--workspace-resolution", "0.1"]
    assert main(args) == 2
    assert "give --workspace-resolution or --ompl-validator, not both" in capsys.readouterr().err


def test_benchmark_with_the_workspace_validator(tmp_path, capsys, by_count):
    out = tmp_path / "bench"
    args = ["benchmark", "--robot", "lshape", "--scenes", "window", "--planners", "rrtconnect",
            "--metrics", "euclidean", "--runs", "1", "--time", "2", "--out", str(out),
            "--quiet", "--no-reference", "--workspace-resolution", "0.05", "--json"]  # fmt: skip
    assert main(args) == 0
    printed = capsys.readouterr().out
    assert "every 0.05 m of displacement" in printed
    (row,) = json.loads(printed.strip().splitlines()[-1])["summary"]
    assert row["solved"] == 1 and row["checks_per_solved"] > 0
    assert by_count == ["RRTConnect[euclidean]"]
    con = sqlite3.connect(out / "lshape.db")
    assert con.execute("select motion_validator from experiments").fetchone()[0] == (
        "workspace 0.05 m"
    )
    args[-2] = "0"
    assert main(args) == 2
    assert "workspace resolution must be a positive number" in capsys.readouterr().err


def test_benchmark_unknown_metric(tmp_path, capsys):
    assert (
        main(
            [
                "benchmark",
                "--robot",
                "lshape",
                "--scenes",
                "window",
                "--metrics",
                "sv,foo",
                "--out",
                str(tmp_path),
                "--quiet",
            ]
        )
        == 2
    )
    assert "unknown metric 'foo'" in capsys.readouterr().err


def test_benchmark_reads_motionbenchmaker_folders(tmp_path, capsys):
    import shutil

    import sv_planning as sv

    data = sv.planning.__path__[0] + "/data"
    folder = tmp_path / "windows"
    folder.mkdir()
    shutil.copy(f"{data}/lshape_window_scene.yaml", folder / "scene0001.yaml")
    shutil.copy(f"{data}/lshape_window_request.yaml", folder / "request0001.yaml")
    out = tmp_path / "bench"
    assert (
        main(
            [
                "benchmark",
                "--robot",
                "lshape",
                "--scenes",
                str(folder),
                "--planners",
                "rrtconnect",
                "--metrics",
                "euclidean",
                "--runs",
                "1",
                "--time",
                "2",
                "--no-reference",
                "--out",
                str(out),
                "--quiet",
                "--json",
            ]
        )
        == 0
    )
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert [r["scene"] for r in result["summary"]] == ["windows"]
    (folder / "request0001.yaml").unlink()
    assert (
        main(
            [
                "benchmark",
                "--robot",
                "lshape",
                "--scenes",
                str(folder),
                "--out",
                str(out),
                "--quiet",
            ]
        )
        == 2
    )
    assert "no request0001.yaml beside it" in capsys.readouterr().err


def test_benchmark_pools_the_problems_of_a_scene(tmp_path, capsys):
    from sv_planning.benchmarking import success_curves

    out = tmp_path / "bench"
    args = ["benchmark", "--robot", "lshape", "--scenes", "window", "--planners", "rrtconnect"]
    args += ["--metrics", "euclidean", "--runs", "2", "--problems", "2", "--time", "2"]
    assert main(args + ["--no-reference", "--out", str(out), "--quiet", "--json"]) == 0
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert [(r["scene"], r["runs"]) for r in result["summary"]] == [("window", 4)]
    assert (out / "lshape-window-0.log").exists() and (out / "lshape-window-1.log").exists()
    assert (out / "lshape_success.png").stat().st_size > 0
    con = sqlite3.connect(out / "lshape.db")
    seeds = sorted(int(r[0]) for r in con.execute("select problem_seed from experiments"))
    assert seeds == [0, 1]
    t, share = success_curves(out / "lshape.db")["window"]["RRTConnect[euclidean]"]
    assert t[0] == 0 and t[-1] >= 2.0 and (np.diff(share) >= 0).all()
    assert share[-1] == result["summary"][0]["solved"] / 4


def test_run_seeds_name_the_problem_and_the_run():
    from sv_planning.benchmarking import run_seed

    seeds = {run_seed(p, r) for p in ("window-0", "window-1", "room-0") for r in (0, 1)}
    assert len(seeds) == 6
    assert run_seed("window-1", 1) == run_seed("window-1", 1)


def test_benchmark_needs_a_problem_per_scene(tmp_path, capsys):
    out = tmp_path / "bench"
    args = ["benchmark", "--robot", "lshape", "--scenes", "window", "--problems", "0"]
    assert main(args + ["--out", str(out), "--quiet"]) == 2
    assert "problems must be >= 1" in capsys.readouterr().err
    assert not out.exists()


def test_benchmark_sets_the_tree_planners_range(tmp_path, capsys, monkeypatch):
    import sv_planning.planning as planning

    made, make = [], planning.make_planner

    def recording(name, si, metric=None, **options):
        made.append(make(name, si, metric, **options))
        return made[-1]

    monkeypatch.setattr(planning, "make_planner", recording)
    out = tmp_path / "bench"
    args = ["benchmark", "--robot", "lshape", "--scenes", "window",
            "--planners", "rrt,rrtconnectbackoff", "--metrics", "euclidean", "--runs", "1",
            "--time", "1", "--out", str(out), "--quiet", "--range=5%", "--json"]  # fmt: skip
    assert main(args) == 0
    assert "tree planners' range 5%" in capsys.readouterr().out
    con = sqlite3.connect(out / "lshape.db")
    assert con.execute("select tree_range from experiments").fetchone()[0] == "5%"
    # OMPL's RRT-Connect (it logs its settings) got 5 % of the L-shape's maximum extent
    (settings,) = con.execute(
        "select settings from plannerConfigs where name = 'geometric_RRTConnect'"
    ).fetchone()
    (extent,) = [float(v) for k, v in _settings(settings) if k == "range"]
    assert extent == pytest.approx(0.05 * 12.0597, rel=1e-4)
    rrt, backoff = made  # and so did ours
    assert rrt.range() == backoff.range() == pytest.approx(extent, rel=1e-5)
    assert backoff.options.backoff == 0.25
    names = {n for (n,) in con.execute("select name from plannerConfigs")}
    assert {"geometric_RRT[euclidean]", "geometric_RRTConnectBackoff[euclidean]"} <= names
    for bad in ("0", "-3%", "wide", "nan", "inf%"):
        args[args.index("--range=5%")] = f"--range={bad}"
        assert main(args) == 2
        assert "range must be a positive C-space length" in capsys.readouterr().err
        args[args.index(f"--range={bad}")] = "--range=5%"
    assert len(made) == 2  # each bad range refused before a planner was made


def _settings(text: str):
    """OMPL's ``key = value\n;`` planner settings."""
    for item in text.split(";"):
        if "=" in item:
            key, value = item.split("=", 1)
            yield key.strip(), value.strip()


def test_benchmark_takes_the_sv_network_by_variant_or_folder(tmp_path, capsys):
    from sv_planning.learn.checkpoint import MODELS_DIR

    out = tmp_path / "bench"
    args = ["benchmark", "--robot", "lshape", "--scenes", "window", "--planners", "rrt",
            "--metrics", "sv", "--runs", "1", "--time", "1", "--out", str(out), "--quiet",
            "--no-reference", "--model", str(MODELS_DIR / "lshape" / "fast")]  # fmt: skip
    assert main(args) == 0
    con = sqlite3.connect(out / "lshape.db")
    assert con.execute("select sv_model from experiments").fetchone()[0].endswith("lshape/fast")
    con.close()
    capsys.readouterr()
    args[-1] = str(MODELS_DIR / "panda" / "fast")  # another robot's checkpoint
    assert main(args) == 2
    assert "panda" in capsys.readouterr().err
    args[-1] = "no-such-variant"
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "no pretrained 'no-such-variant' model for 'lshape'" in err and "lshape/fast" in err
    assert (out / "lshape.db").exists()  # the first run's database is still there


def test_summary_and_plots_of_a_benchmark_that_solved_nothing(tmp_path):
    # OMPL's statistics script writes no solution_length column when no run found a path
    from sv_planning.benchmarking import plot, plot_success, summary

    db = tmp_path / "none.db"
    with sqlite3.connect(db) as con:
        con.execute("create table experiments (id integer, name text, timelimit real)")
        con.execute("create table plannerConfigs (id integer, name text)")
        con.execute(
            "create table runs (experimentid integer, plannerid integer, solved integer,"
            " time real, collision_checks integer)"
        )
        con.execute("insert into experiments values (0, 'lshape-narrow-0', 1.0)")
        con.execute("insert into plannerConfigs values (0, 'geometric_RRTConnect[euclidean]')")
        con.executemany("insert into runs values (0, 0, 0, ?, 900)", [(1.01,), (1.02,)])
    (row,) = summary(db)
    assert (row["scene"], row["planner"], row["runs"], row["solved"]) == (
        "lshape-narrow-0",
        "RRTConnect[euclidean]",
        2,
        0,
    )
    assert plot(db, tmp_path / "time.png").stat().st_size > 1000
    assert plot_success(db, tmp_path / "success.png").stat().st_size > 1000


def test_benchmark_runs_the_reference_planners_named(tmp_path, capsys, by_count):
    out = tmp_path / "bench"
    args = ["benchmark", "--robot", "lshape", "--scenes", "room", "--planners", "rrt",
            "--metrics", "se3", "--references", "kpiece1,rrtconnect", "--runs", "1",
            "--time", "1", "--out", str(out), "--quiet", "--json"]  # fmt: skip
    assert main(args) == 0
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert {r["planner"] for r in result["summary"]} == {"RRT[se3]", "KPIECE1", "RRTConnect"}
    recorded = json.loads((out / "benchmark.json").read_text())
    assert recorded["references"] == ["kpiece1", "rrtconnect"]
