"""The statistics of benchmarks.planning.comparison's paired tables."""

import math
import re

import pytest

from benchmarks.planning import comparison


def test_sign_test_is_the_exact_binomial_tail():
    assert comparison.sign_test(0, 0) == 1.0
    assert comparison.sign_test(6, 0) == pytest.approx(2 / 64)
    assert comparison.sign_test(0, 6) == comparison.sign_test(6, 0)
    assert comparison.sign_test(5, 7) == pytest.approx(
        2 * sum(math.comb(12, k) for k in range(6)) / 4096
    )
    assert comparison.sign_test(4, 4) == 1.0


def test_paired_checks_and_success():
    # three problems: SV′ solves with half, the same and twice Euclidean's checks; a fourth
    # only Euclidean distance solves
    Run = comparison.Run
    problems = {}
    for i, (mine, theirs) in enumerate([(50, 100), (80, 80), (200, 100), (None, 70)]):
        problems[(f"p{i}", "RRT[sv]")] = [Run(mine is not None, mine, 1.0)]
        problems[(f"p{i}", "RRT[euclidean]")] = [Run(True, theirs, 1.0)]
    checks = comparison._paired(problems, "RRT", "sv")
    mean, low, high, counts = re.fullmatch(r"(\S+)x \[(\S+), (\S+)\], (.*)", checks).groups()
    assert mean == "1.00" and counts == "1/3 (1 equal)"
    assert 0.5 <= float(low) < 1.0 < float(high) <= 2.0
    assert comparison._paired_success(problems, "RRT", "sv") == "+0 −1 of 4, p 1.00"


def test_time_against_the_clock():
    Run = comparison.Run
    # (SV′, Euclidean) runs per problem, a 5 s limit: faster; slower; neither solved;
    # only SV′ solved; and an unsolved run that stopped early still counts as the limit
    pairs = [
        ([Run(True, 10, 1.0)], [Run(True, 10, 2.0)]),
        ([Run(False, None, 5.0)], [Run(True, 10, 4.0)]),
        ([Run(False, None, 5.0)], [Run(False, None, 5.0)]),
        ([Run(True, 10, 0.3)], [Run(False, None, 5.0)]),
        ([Run(False, None, 0.2)], [Run(True, 10, 3.0)]),
    ]
    problems = {}
    for i, (mine, theirs) in enumerate(pairs):
        problems[(f"p{i}", "RRT[sv]")] = mine
        problems[(f"p{i}", "RRT[euclidean]")] = theirs
    assert comparison._paired_time(problems, "RRT", "sv", 5.0) == "+2 −2 of 4, p 1.00"
    # only the first problem was solved by both: SV′ took half the time
    assert comparison._paired(problems, "RRT", "sv", "time") == "0.50x [0.50, 0.50], 1/1"
    sv_runs = [r for mine, _ in pairs for r in mine]
    assert comparison.solved_within(sv_runs, 5.0) == [1, 2, 2]
    assert comparison.solved_within(sv_runs, 5.0, shares=(0.01, 1.0)) == [0, 2]


def test_report_of_an_earlier_benchmark(tmp_path, capsys, monkeypatch):
    import json
    import sqlite3

    from ompl import base as ob

    from sv_planning.cli import main
    from sv_planning.planning.planner import MetricPlanner

    solve = MetricPlanner.solve

    def solve_by_count(self, ptc):  # our planners stop on a count, not at --time
        return solve(self, ob.PlannerTerminationCondition(
            lambda: self.counters["iterations"] >= 3000))  # fmt: skip

    monkeypatch.setattr(MetricPlanner, "solve", solve_by_count)

    out = tmp_path / "set" / "lshape"
    args = ["benchmark", "--robot", "lshape", "--scenes", "window", "--planners", "rrtconnect",
            "--metrics", "sv,euclidean", "--runs", "2", "--time", "2", "--out", str(out),
            "--quiet", "--no-reference"]  # fmt: skip
    assert main(args) == 0
    capsys.readouterr()
    script = ["planning_comparison.py", "--no-run", "--robots", "lshape", "--json"]
    plots = tmp_path / "plots"
    monkeypatch.setattr(
        "sys.argv", [*script, "--also", str(tmp_path / "set"), "--plot", str(plots)]
    )
    comparison.main()
    printed = capsys.readouterr().out
    assert "time limit (s) 2.0" in printed
    assert (plots / "lshape_success.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    result = json.loads(printed.strip().splitlines()[-1])
    con = sqlite3.connect(out / "lshape.db")
    query = (
        "select p.name, sum(r.solved), sum(r.solved and r.time <= 0.2) from runs r"
        " join plannerConfigs p on r.plannerid = p.id group by p.name"
    )
    expected = {name.removeprefix("geometric_"): (s, s01) for name, s, s01 in con.execute(query)}
    rows = {f"{r['planner']}[{r['metric']}]": r for r in result["time"]}
    assert set(rows) == set(expected) == {"RRTConnect[sv]", "RRTConnect[euclidean]"}
    for name, row in rows.items():
        assert row["runs"] == 2
        assert (row["solved"], row["solved_within"]["≤ 0.2 s"]) == expected[name]
        counts = [*row["solved_within"].values(), row["solved"]]
        assert counts == sorted(counts)
    assert rows["RRTConnect[euclidean]"]["faster"] == "-"
    # from the runs themselves: the mean time of each metric's two runs, an unsolved run
    # counting as the 2 s limit; our planners stop on a count, so both solve
    query = (
        "select p.name, avg(case when r.solved then min(r.time, 2.0) else 2.0 end), sum(r.solved)"
        " from runs r join plannerConfigs p on r.plannerid = p.id group by p.name"
    )
    mean = {name.removeprefix("geometric_"): (t, s) for name, t, s in con.execute(query)}
    (sv, sv_solved), (eu, eu_solved) = mean["RRTConnect[sv]"], mean["RRTConnect[euclidean]"]
    assert sv_solved == eu_solved == 2
    faster = f"+{int(sv < eu)} −{int(sv > eu)} of 1, p 1.00"
    assert rows["RRTConnect[sv]"]["faster"] == faster


def test_settings_read_defaults_for_databases_that_predate_them(tmp_path):
    import sqlite3

    old, new = tmp_path / "old.db", tmp_path / "new.db"
    with sqlite3.connect(old) as con:
        con.execute("create table experiments (id integer, name text)")
    with sqlite3.connect(new) as con:
        con.execute("create table experiments (id integer, sv_model text, tree_range text)")
        con.executemany("insert into experiments values (?, ?, ?)", [(1, "fast1", "10%")] * 2)
    assert comparison.recorded_settings(old, "sv_model") == {"fast"}
    assert comparison.recorded_settings(old, "tree_range") == {"20%"}
    assert comparison.recorded_settings(old, "motion_validator") == {"C-space 0.005"}
    assert comparison.recorded_settings(new, "sv_model") == {"fast1"}
    assert comparison.recorded_settings(new, "tree_range") == {"10%"}


def test_a_quick_run_on_another_scene(tmp_path, capsys, monkeypatch):
    import json

    out = tmp_path / "quick"
    log = open(tmp_path / "benchmark.log", "w")  # the benchmark's own output goes to stderr
    monkeypatch.setattr("sys.stderr", log)
    monkeypatch.setattr(
        "sys.argv",
        ["planning_comparison.py", "--quick", "--robots", "lshape", "--scenes", "narrow,room",
         "--planners", "rrtconnect", "--metrics", "euclidean", "--no-reference",
         "--out", str(out), "--json"],
    )  # fmt: skip
    comparison.main()
    log.close()
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert "Running experiment lshape-narrow." in (tmp_path / "benchmark.log").read_text()
    # --quick keeps the first scene given: one problem, one run
    assert [(r["scene"], r["runs"]) for r in result["summary"]] == [("narrow", 1)]
    assert (out / "lshape" / "lshape.db").is_file()


@pytest.mark.parametrize(
    "args, message",
    [
        (["--robots", "ur5"], "unknown robot 'ur5'"),
        (["--robots", "lshape", "--scenes", "bookshelf"], "not a scene of lshape"),
    ],
)
def test_unknown_robots_and_scenes_are_refused_up_front(
    tmp_path, capsys, monkeypatch, args, message
):
    out = tmp_path / "never"
    monkeypatch.setattr("sys.argv", ["planning_comparison.py", *args, "--out", str(out)])
    with pytest.raises(SystemExit) as exit:
        comparison.main()
    assert exit.value.code == 2 and message in capsys.readouterr().err
    assert not out.exists()


def test_paired_ratio_is_the_geometric_mean_of_per_problem_ratios_with_its_bootstrap():
    """Recomputed by hand: per problem the mean checks of the solved runs of each metric, the
    ratio's logarithm, their mean (the geometric mean of the ratios, not the ratio of the
    means nor their arithmetic mean) and the percentile bootstrap of that mean over problems
    (10 000 resamples, seed 0)."""
    import numpy as np

    Run = comparison.Run
    # (SV′ runs' checks, Euclidean runs' checks); None: an unsolved run, left out of the mean
    data = [([10, 30], [40]), ([90], [30, 30]), ([50, None], [100]), ([7], [7]), ([64], [16])]
    problems = {}
    for i, (mine, theirs) in enumerate(data):
        problems[(f"p{i}", "PRM[sv]")] = [Run(c is not None, c, 1.0) for c in mine]
        problems[(f"p{i}", "PRM[euclidean]")] = [Run(True, c, 1.0) for c in theirs]
    ratios = []
    for mine, theirs in data:
        solved = [c for c in mine if c is not None]
        ratios.append((sum(solved) / len(solved)) / (sum(theirs) / len(theirs)))
    assert ratios == pytest.approx([0.5, 3.0, 0.5, 1.0, 4.0])
    logs = np.log(ratios)
    rng = np.random.default_rng(0)
    means = logs[rng.integers(0, 5, (10_000, 5))].mean(axis=1)
    low, high = np.exp(np.percentile(means, [2.5, 97.5]))
    r = comparison.paired_ratio(problems, "PRM", "sv")
    assert r.mean == pytest.approx(math.exp(logs.mean()))  # 1.2457...
    assert r.mean != pytest.approx(np.mean(ratios)) and r.mean != pytest.approx(
        sum(sum(c for c in m if c) for m, _ in data) / sum(sum(t) for _, t in data)
    )
    assert (r.low, r.high) == pytest.approx((low, high))
    assert (r.fewer, r.equal, r.problems) == (2, 1, 5)
