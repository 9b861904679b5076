"""The benchmark's summary and success curves, recomputed from the raw runs by hand.

A database in the layout ``ompl_benchmark_statistics`` writes (experiments, plannerConfigs,
runs) is built row by row with values chosen so that a median, a mean, a maximum and a
quartile of them all differ, and so that a run left unsolved would change each figure if it
were counted.
"""

import sqlite3
import statistics

import numpy as np
import pytest

from sv_planning.benchmarking import success_curves, summary

# (scene, planner, solved, time, length, checks, attempts, failures, path_sv)
RUNS = [
    ("table", "geometric_RRT[embedding]", 1, 0.5, 3.0, 100, 10, 2, 0.20),
    ("table", "geometric_RRT[embedding]", 1, 1.5, 5.0, 400, 20, 10, 0.40),
    ("table", "geometric_RRT[embedding]", 1, 4.0, 4.0, 250, 30, 3, 0.10),
    ("table", "geometric_RRT[embedding]", 1, 0.7, 9.0, 130, 40, 25, 0.90),
    ("table", "geometric_RRT[embedding]", 0, 5.0, None, 9999, 500, 400, None),
    ("table", "geometric_RRT[euclidean]", 1, 2.0, 6.0, 300, 12, 6, 0.50),
    ("table", "geometric_RRT[euclidean]", 0, 5.0, None, 7777, 300, 200, None),
    ("shelf", "geometric_RRT[embedding]", 0, 5.0, None, 1234, 50, 40, None),
]


@pytest.fixture
def db(tmp_path):
    path = tmp_path / "bench.db"
    con = sqlite3.connect(path)
    con.execute("create table experiments (id integer primary key, name text, timelimit real)")
    con.execute("create table plannerConfigs (id integer primary key, name text)")
    con.execute(
        "create table runs (id integer primary key, experimentid integer, plannerid integer,"
        " solved integer, time real, solution_length real, collision_checks integer,"
        " local_planner_attempts integer, local_planner_failures integer, path_sv real)"
    )
    experiments, planners = {}, {}
    for scene, planner, *values in RUNS:
        e = experiments.setdefault(scene, len(experiments) + 1)
        p = planners.setdefault(planner, len(planners) + 1)
        if len(experiments) > con.execute("select count(*) from experiments").fetchone()[0]:
            con.execute("insert into experiments values (?, ?, ?)", (e, scene, 5.0))
        if len(planners) > con.execute("select count(*) from plannerConfigs").fetchone()[0]:
            con.execute("insert into plannerConfigs values (?, ?)", (p, planner))
        con.execute(
            "insert into runs (experimentid, plannerid, solved, time, solution_length,"
            " collision_checks, local_planner_attempts, local_planner_failures, path_sv)"
            " values (?, ?, ?, ?, ?, ?, ?, ?, ?)",
            (e, p, *values),
        )
    con.commit()
    con.close()
    return path


def _by_hand(scene: str, planner: str) -> dict:
    rows = [r for r in RUNS if r[0] == scene and r[1] == "geometric_" + planner]
    solved = [r for r in rows if r[2]]
    out = {"scene": scene, "planner": planner, "runs": len(rows), "solved": len(solved)}
    if not solved:
        return out
    times = sorted(r[3] for r in solved)
    # numpy's default quantile: linear between the closest ranks, (n - 1) q
    def quantile(q):
        pos = (len(times) - 1) * q
        lo, hi = int(np.floor(pos)), int(np.ceil(pos))
        return times[lo] + (times[hi] - times[lo]) * (pos - lo)

    out.update(
        time_q1=quantile(0.25),
        time_median=statistics.median(times),
        time_q3=quantile(0.75),
        path_length=statistics.median(r[4] for r in solved),
        checks_per_solved=statistics.mean(r[5] for r in solved),
        local_failure_fraction=sum(r[7] for r in solved) / sum(r[6] for r in solved),
        path_sv=statistics.median(r[8] for r in solved),
    )
    return out


def test_summary_is_the_runs_recomputed(db):
    got = summary(db)
    assert [(e["scene"], e["planner"]) for e in got] == [
        ("shelf", "RRT[embedding]"),
        ("table", "RRT[embedding]"),
        ("table", "RRT[euclidean]"),
    ]
    for entry in got:
        want = _by_hand(entry["scene"], entry["planner"])
        assert entry.keys() == want.keys()
        for key, value in want.items():
            assert entry[key] == pytest.approx(value), key


def test_the_hand_values_tell_the_statistics_apart():
    """The data are such that a maximum, a mean or counting the unsolved run would show."""
    want = _by_hand("table", "RRT[embedding]")
    assert want["time_median"] == pytest.approx(1.1)  # (0.7 + 1.5) / 2
    assert want["time_median"] not in (4.0, statistics.mean([0.5, 1.5, 4.0, 0.7]))
    assert want["path_length"] == pytest.approx(4.5)
    assert want["checks_per_solved"] == pytest.approx(220.0)
    assert want["local_failure_fraction"] == pytest.approx(40 / 100)
    assert want["path_sv"] == pytest.approx(0.30)


def test_success_curves_count_each_solved_run_from_its_time(db):
    curves = success_curves(db)
    grid, share = curves["table"]["RRT[embedding]"]
    assert grid[0] == 0.0 and grid[-1] == pytest.approx(5.0)
    for t, s in zip(grid, share):
        solved_by_t = sum(1 for r in RUNS[:5] if r[2] and r[3] <= t)
        assert s == pytest.approx(solved_by_t / 5)
    assert share[-1] == pytest.approx(4 / 5)  # the unsolved run never counts
    _, shelf = curves["shelf"]["RRT[embedding]"]
    assert np.all(shelf == 0.0)
