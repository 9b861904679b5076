"""Every script in examples/ runs as its docstring says, with a short time budget."""

import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).parents[1] / "examples"
OMPL_LOG = re.compile(r"(Debug|Info|Warning|Error): ")


# runs a script with our planners stopping after a number of iterations, whatever its --time,
# and OMPL's RNG seeded first (a script may seed it again)
BY_COUNT = """
import runpy, sys
from ompl import base as ob
from ompl import util as ou
from sv_planning.planning.planner import MetricPlanner
ou.RNG.setSeed(1)
solve = MetricPlanner.solve
def by_count(self, ptc):
    return solve(self, ob.PlannerTerminationCondition(
        lambda: self.counters["iterations"] >= {iterations}))
MetricPlanner.solve = by_count
sys.argv = sys.argv[1:]
runpy.run_path(sys.argv[0], run_name="__main__")
"""


def run_by_count(script: str | Path, iterations: int, *args: str) -> str:
    """Run ``script`` (a name in examples/, or a path) as ``BY_COUNT`` says; its stdout."""
    code = BY_COUNT.format(iterations=iterations)
    proc = subprocess.run(
        [sys.executable, "-c", code, str(EXAMPLES / script), *args],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc.stdout


def printed(out: str) -> list[str]:
    """The script's own lines, without OMPL's log messages (which go to stdout)."""
    return [line for line in out.splitlines() if line and not OMPL_LOG.match(line)]


def test_every_example_is_tested():
    tested = {
        "plan_iiwa14_shelf.py",
        "plan_lshape_window.py",
        "plan_panda_table.py",
        "show_panda_shelf.py",
    }
    assert {p.name for p in EXAMPLES.glob("*.py")} == tested


@pytest.mark.parametrize(
    "planner, metric",
    [("rrtconnectbackoff", None), ("lazyprmheaviest", None), ("rrtconnectbackoff", "prefilter")],
)
def test_iiwa14_example_plans_with_the_embedding_or_prefilter_and_euclidean_distance(
    planner, metric
):
    extra = ["--metric", metric] if metric else []
    out = run_by_count("plan_iiwa14_shelf.py", 2000, "--time", "0.001", "--planner", planner, *extra)
    lines = printed(out)
    names = {"rrtconnectbackoff": "RRTConnectBackoff", "lazyprmheaviest": "LazyPRMheaviest"}
    assert [line.split()[0] for line in lines] == [
        f"{names[planner]}[{metric or 'embedding'}]",
        f"{names[planner]}[euclidean]",
    ]
    for line in lines:
        assert int(line.split("checks")[0].split()[-1]) > 0  # the validator was asked


def test_lshape_example_compares_two_metrics():
    out = run_by_count("plan_lshape_window.py", 3000, "--time", "0.001")
    assert [line.split()[0] for line in printed(out)] == [
        "RRTConnect[euclidean]",
        "RRTConnect[sv]",
    ]


def test_panda_example_prints_a_status_and_its_counters():
    out = run_by_count("plan_panda_table.py", 2000, "--time", "0.001")
    status, counters = printed(out)
    assert status.startswith("Exact solution: ")
    waypoints = int(status.split(": ")[1].split()[0])
    assert waypoints >= 2 and float(status.split("SV' ")[1].split()[0]) > 0
    counters = ast.literal_eval(counters)
    assert counters["collision_checks"] > 0 and counters["metric_calls"] > 0
    assert counters["graph_states"] >= waypoints


def test_show_example_writes_both_pages(tmp_path):
    from viz.viz_helpers import read_page

    out = run_by_count("show_panda_shelf.py", 3000, "--out", str(tmp_path), "--time", "0.001")
    sweep = read_page(tmp_path / "panda_sweep.html")
    assert "/meshcat/swept_volume" in sweep.objects()
    assert any(p.startswith("/meshcat/start/visuals/panda_link") for p in sweep.objects())
    solved = [line.split()[0] for line in printed(out) if "Exact solution" in line]
    assert len(solved) == 2  # both metrics' paths, each drawn with its swept volume
    shelf = read_page(tmp_path / "panda_shelf.html")
    for name in solved:
        assert f"/meshcat/{name}/swept_volume" in shelf.objects()
