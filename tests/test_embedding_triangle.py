"""benchmarks.research.embedding_triangle: labeled triples and translation–turn quadruples."""

import json
import sys

import pytest

from benchmarks.research import embedding_triangle as triangle
from sv_planning.errors import SVPlanningError


def test_labels_on_the_segment_keep_the_triangle_inequality():
    report = triangle.triangle("lshape", 20, [0.0])
    row = report["spreads"]["0.0"]
    assert row["above 1.0"] == 0.0 and row["max"] <= 1.0


def test_a_long_translation_changes_with_the_orientation_more_than_a_metric_allows():
    report = triangle.turns("lshape", 40, [0.0, 2.0], [0.03])
    still, long = report["sets"]["0.0 m, spread 0.03"], report["sets"]["2.0 m, spread 0.03"]
    # no translation: the left side is the robot's own volume at two orientations, equal
    # but for the grid's rounding
    assert still["above 1.0"] == 0.0 and still["median"] < 0.1
    assert long["above 1.0"] > 0.25 and long["median"] > 0.5


def test_turns_need_a_free_body():
    with pytest.raises(SVPlanningError, match="shift-invariant coordinates"):
        triangle.turns("iiwa14", 4, [1.0], [0.1])


def test_the_turns_command_prints_a_row_per_length_and_spread(monkeypatch, capsys):
    argv = ["embedding_triangle.py", "--turns", "--triples", "6", "--lengths", "0.5,1",
            "--spreads", "0.1", "--json"]  # fmt: skip
    monkeypatch.setattr(sys, "argv", argv)
    triangle.main()
    out = capsys.readouterr().out.strip().splitlines()
    report = json.loads(out[-1])
    assert list(report) == ["lshape"]
    assert list(report["lshape"]["sets"]) == ["0.5 m, spread 0.1", "1.0 m, spread 0.1"]
    assert sum(line.startswith("| lshape") for line in out) == 2
