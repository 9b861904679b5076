"""The statistics of benchmarks/planning_comparison.py's paired tables."""

import importlib.util
import math
import re
from pathlib import Path

import pytest

path = Path(__file__).parents[1] / "benchmarks" / "planning_comparison.py"
spec = importlib.util.spec_from_file_location("planning_comparison", path)
comparison = importlib.util.module_from_spec(spec)
spec.loader.exec_module(comparison)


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
    problems = {}
    for i, (mine, theirs) in enumerate([(50, 100), (80, 80), (200, 100), (None, 70)]):
        problems[(f"p{i}", "RRT[sv]")] = [(mine is not None, mine)]
        problems[(f"p{i}", "RRT[euclidean]")] = [(True, theirs)]
    checks = comparison._paired(problems, "RRT", "sv")
    mean, low, high, counts = re.fullmatch(r"(\S+)x \[(\S+), (\S+)\], (.*)", checks).groups()
    assert mean == "1.00" and counts == "1/3 (1 equal)"
    assert 0.5 <= float(low) < 1.0 < float(high) <= 2.0
    assert comparison._paired_success(problems, "RRT", "sv") == "+0 −1 of 4, p 1.00"


def test_settings_read_defaults_for_databases_that_predate_them(tmp_path):
    import sqlite3

    old, new = tmp_path / "old.db", tmp_path / "new.db"
    with sqlite3.connect(old) as con:
        con.execute("create table experiments (id integer, name text)")
    with sqlite3.connect(new) as con:
        con.execute("create table experiments (id integer, sv_model text, tree_range text)")
        con.executemany("insert into experiments values (?, ?, ?)", [(1, "fast1", "10%")] * 2)
    assert comparison._settings(old, "sv_model") == {"fast"}
    assert comparison._settings(old, "tree_range") == {"20%"}
    assert comparison._settings(old, "motion_validator") == {"C-space 0.005"}
    assert comparison._settings(new, "sv_model") == {"fast1"}
    assert comparison._settings(new, "tree_range") == {"10%"}
