"""benchmarks.planning.compare_runs: two benchmark folders of the same problems side by side."""

import sys

import pytest
from test_goal_summary import write_db

from benchmarks.planning import compare_runs as cmp


def test_solved_times_and_the_metric_ratio_by_hand(tmp_path, capsys, monkeypatch):
    b, e = "RRTConnectBackoff[prefilter]", "RRTConnectBackoff[euclidean]"
    write_db(tmp_path / "before" / "panda" / "panda.db", [
        ("p0", b, True, 100, 1.0), ("p0", e, True, 200, 2.0),
        ("p1", b, True, 300, 4.0), ("p1", e, False, 900, 5.0),
    ])  # fmt: skip
    write_db(tmp_path / "after" / "panda" / "panda.db", [
        ("p0", b, True, 100, 0.25), ("p0", e, True, 200, 0.5),
        ("p1", b, True, 300, 1.0), ("p1", e, True, 400, 0.5),
    ])  # fmt: skip
    rows = {r["planner"]: r for r in cmp.compare(cmp.read(tmp_path / "before", "panda"),
                                                   cmp.read(tmp_path / "after", "panda"))}  # fmt: skip
    assert rows[b]["solved"] == [2, 2] and rows[e]["solved"] == [1, 2]
    assert rows[b]["time_ratio"] == pytest.approx(0.25)  # both problems, 4× faster
    assert rows[b]["median_time"] == [2.5, 0.625]
    assert rows[e]["both"] == 1 and rows[e]["checks_per_solved"] == [200.0, 300.0]
    after = cmp.read(tmp_path / "after", "panda")
    assert cmp.metric_ratio(after, "RRTConnectBackoff") == (pytest.approx((0.5 * 2) ** 0.5), 2)
    argv = ["compare_runs.py", str(tmp_path / "before"), str(tmp_path / "after"), "--robots",
            "panda", "--json"]  # fmt: skip
    monkeypatch.setattr(sys, "argv", argv)
    cmp.main()
    out = capsys.readouterr().out
    assert f"| panda | {b} | 2 / 2 of 2 | 2.500 / 0.625 (2) | 0.25× | 200 / 200 |" in out
    monkeypatch.setattr(sys, "argv", argv[:2] + [str(tmp_path / "gone")])
    with pytest.raises(SystemExit, match="no .*gone"):
        cmp.main()
