"""benchmarks.planning.goal_summary: the README's table from benchmark databases."""

import json
import sqlite3
import sys
from pathlib import Path

import pytest

from benchmarks.planning import goal_summary as goal


def write_db(path: Path, runs: list[tuple[str, str, bool, int, float]], model="fast1") -> None:
    """A database in OMPL's benchmark layout: (problem, planner, solved, checks, time) runs."""
    path.parent.mkdir(parents=True, exist_ok=True)
    problems = sorted({r[0] for r in runs})
    planners = sorted({r[1] for r in runs})
    with sqlite3.connect(path) as con:
        con.execute("create table experiments (id integer, name text, sv_model text)")
        con.execute("create table plannerConfigs (id integer, name text)")
        con.execute(
            "create table runs (experimentid integer, plannerid integer, solved integer,"
            " collision_checks integer, time real)"
        )
        con.executemany(
            "insert into experiments values (?, ?, ?)",
            [(i, p, model) for i, p in enumerate(problems)],
        )
        con.executemany(
            "insert into plannerConfigs values (?, ?)",
            [(i, f"geometric_{p}") for i, p in enumerate(planners)],
        )
        con.executemany(
            "insert into runs values (?, ?, ?, ?, ?)",
            [(problems.index(e), planners.index(p), s, c, t) for e, p, s, c, t in runs],
        )


def test_a_cell_pools_sets_and_pairs_the_checks(tmp_path):
    # set a: SV′ solves p0 with half Euclidean distance's checks, fails p1; set b adds p2,
    # where SV′ needs a quarter; Euclidean distance solves all three
    write_db(tmp_path / "comparison-a" / "panda" / "panda.db", [
        ("p0", "RRT[sv]", True, 50, 0.5), ("p0", "RRT[euclidean]", True, 100, 1.0),
        ("p1", "RRT[sv]", False, 900, 5.0), ("p1", "RRT[euclidean]", True, 300, 2.0),
    ])  # fmt: skip
    write_db(tmp_path / "comparison-b" / "panda" / "panda.db", [
        ("p2", "RRT[sv]", True, 25, 1.0), ("p2", "RRT[euclidean]", True, 100, 1.0),
    ])  # fmt: skip
    problems = goal._problems(tmp_path, "panda", ["a", "b"])
    c = goal.cell(problems, "RRT", "sv")
    assert (c["runs"], c["solved"], c["solved_euclidean"]) == (3, 2, 3)
    assert c["checks_ratio"] == pytest.approx((0.5 * 0.25) ** 0.5, abs=0.005)
    assert not c["goal"]  # fewer checks, but one run fewer solved
    assert c["time_ratio"] == pytest.approx(0.5**0.5)  # p0 half the time, p2 the same
    assert goal._text(c, True) == "2 / 3 of 3, 0.35×; time 0.71×"
    only_a = goal.cell(goal._problems(tmp_path, "panda", ["a"]), "RRT", "sv")
    assert only_a["runs"] == 2 and only_a["checks_ratio"] == pytest.approx(0.5)


def test_the_goal_needs_as_many_solved_and_fewer_checks(tmp_path):
    write_db(tmp_path / "comparison-a" / "lshape" / "lshape.db", [
        ("p0", "RRT[sv]", True, 80, 1.0), ("p0", "RRT[euclidean]", True, 100, 1.0),
        ("p1", "RRT[sv]", True, 120, 1.0), ("p1", "RRT[euclidean]", False, 300, 5.0),
    ])  # fmt: skip
    c = goal.cell(goal._problems(tmp_path, "lshape", ["a"]), "RRT", "sv")
    assert c["goal"] and goal._text(c, False) == "2 / 1, 0.80× ✓; time 1.00×"


def test_missing_or_unlike_sets_are_refused(tmp_path):
    with pytest.raises(SystemExit, match="no .*comparison-gone.*docs/results.md"):
        goal._problems(tmp_path, "panda", ["gone"])
    write_db(tmp_path / "comparison-a" / "panda" / "panda.db", [("p0", "RRT[sv]", True, 1, 1.0)])
    write_db(
        tmp_path / "comparison-b" / "panda" / "panda.db",
        [("p1", "RRT[sv]", True, 1, 1.0)],
        model="fast",
    )
    with pytest.raises(SystemExit, match="differ in .*sv_model"):
        goal._problems(tmp_path, "panda", ["a", "b"])


def test_rows_name_known_planners_metrics_and_robots():
    for _, planner, metric, validator, sets in goal.ROWS + goal.EXACT_ROWS:
        assert planner in goal.comparison.PLANNERS
        assert metric in goal.METRIC_NAMES
        assert validator in ("OMPL's", "workspace")
        assert set(sets) <= set(goal.ROBOTS) and all(sets.values())


def test_main_prints_the_table_plot_and_json(tmp_path, capsys, monkeypatch):
    runs = [("p0", "RRT[sv]", True, 50, 1.0), ("p0", "RRT[euclidean]", True, 100, 1.0)]
    for robot in goal.ROBOTS:
        write_db(tmp_path / "comparison-s" / robot / f"{robot}.db", runs)
    monkeypatch.setattr(
        goal, "ROWS", [("RRT", "RRT", "sv", "OMPL's", dict.fromkeys(goal.ROBOTS, ["s"]))]
    )
    png = tmp_path / "goal.png"
    monkeypatch.setattr(
        sys, "argv", ["goal_summary.py", "--bench", str(tmp_path), "--plot", str(png), "--json"]
    )
    goal.main()
    lines = capsys.readouterr().out.strip().splitlines()
    cells = ["1 / 1 of 1, 0.50× ✓; time 1.00×"] * 3
    assert lines[2] == "| RRT; SV′ | OMPL's | " + " | ".join(cells) + " |"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    (row,) = json.loads(lines[-1])
    assert all(c["goal"] for c in row["cells"].values())


def test_metrics_picks_rows_whose_sets_alone_need_be_there(tmp_path, capsys, monkeypatch):
    runs = [("p0", "RRT[embedding]", True, 30, 1.0), ("p0", "RRT[euclidean]", True, 100, 1.0)]
    write_db(tmp_path / "comparison-e" / "panda" / "panda.db", runs)
    monkeypatch.setattr(goal, "ROWS", [
        ("RRT", "RRT", "sv", "OMPL's", {"panda": ["absent"]}),
        ("RRT", "RRT", "embedding", "OMPL's", {"panda": ["e"]}),
    ])  # fmt: skip
    argv = ["goal_summary.py", "--bench", str(tmp_path), "--metrics", "embedding"]
    monkeypatch.setattr(sys, "argv", argv)
    goal.main()
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 3 and lines[2].startswith("| RRT; SV′ embedding | OMPL's |")
    assert "1 / 1 of 1, 0.30× ✓" in lines[2]
    monkeypatch.setattr(
        goal, "EXACT_ROWS", [("RRT", "RRT", "embedding", "OMPL's", {"panda": ["e"]})]
    )
    monkeypatch.setattr(sys, "argv", [*argv[:3], "--rows", "exact"])  # the sv row is not there
    goal.main()
    assert capsys.readouterr().out.strip().splitlines()[2] == lines[2]
    monkeypatch.setattr(sys, "argv", argv[:3])  # every row: the sv row's set is missing
    with pytest.raises(SystemExit, match="comparison-absent"):
        goal.main()
