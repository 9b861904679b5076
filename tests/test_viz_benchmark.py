"""benchmarks.system.viz_cost: a quick run prints its table and one JSON object."""

import json

from benchmarks.system import viz_cost as bench


def test_lshape_run_reports_both_pages(capsys):
    bench.main(["--robots", "lshape", "--repeats", "1", "--quiet", "--json"])
    out = capsys.readouterr().out.strip().splitlines()
    report = json.loads(out[-1])
    sweep, path = report["rows"]
    assert (sweep["page"], path["page"]) == ("sweep", "path")
    assert abs(sweep["cubes"] - bench.CUBES) <= 0.02 * bench.CUBES
    assert path["waypoints"] == bench.WAYPOINTS
    for row in report["rows"]:
        assert row["page_s"] > 0 and 0.5 < row["mb"] < 10 and row["faces"] > 0
    assert report["budget_met"] == all(r["page_s"] < 1 and r["mb"] < 10 for r in report["rows"])
    assert any(line.startswith("lshape   sweep") for line in out)
