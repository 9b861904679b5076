"""The demo's paired table, on hand-made runs."""

import pytest

from sv_planning.demo import paired


def _run(problem, metric, solved, checks, rep=0):
    return {"robot": "panda", "planner": "rrt", "problem": problem, "rep": rep,
            "metric": metric, "solved": solved, "collision_checks": checks}  # fmt: skip


def test_the_checks_ratio_is_the_geometric_mean_over_runs_both_solved():
    runs = [
        _run("a", "sv", True, 100), _run("a", "euclidean", True, 400),  # 0.25
        _run("b", "sv", True, 400), _run("b", "euclidean", True, 100),  # 4
        _run("c", "sv", True, 10), _run("c", "euclidean", False, 99999),  # not paired
        _run("a", "sv", True, 50, rep=1), _run("a", "euclidean", True, 50, rep=1),  # 1
    ]  # fmt: skip
    (row,) = paired(runs)
    assert (row["runs"], row["solved_sv"], row["solved_euclidean"], row["both_solved"]) == (
        4, 4, 3, 3,
    )  # fmt: skip
    assert row["checks_ratio"] == pytest.approx(1.0)
    assert row["goal"] is False  # not fewer checks


def test_the_goal_needs_as_many_solved_and_fewer_checks():
    fewer = [_run("a", "sv", True, 10), _run("a", "euclidean", True, 20)]
    assert paired(fewer)[0]["goal"] is True
    lost = fewer + [_run("b", "sv", False, 10), _run("b", "euclidean", True, 20)]
    assert paired(lost)[0]["goal"] is False
    none = [_run("a", "sv", False, 10), _run("a", "euclidean", False, 20)]
    assert paired(none)[0]["checks_ratio"] is None and paired(none)[0]["goal"] is False
