"""Every script in examples/ runs as its docstring says, with a short time budget."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).parents[1] / "examples"
OMPL_LOG = re.compile(r"(Debug|Info|Warning|Error): ")


def run(script: str, *args: str) -> str:
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / script), *args],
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
    tested = {"plan_iiwa14_shelf.py", "plan_lshape_window.py", "plan_panda_table.py"}
    assert {p.name for p in EXAMPLES.glob("*.py")} == tested


@pytest.mark.parametrize("planner", ["rrtconnectbackoff", "lazyprmheaviest"])
def test_iiwa14_example_plans_with_the_prefilter_and_euclidean_distance(planner):
    out = run("plan_iiwa14_shelf.py", "--time", "0.5", "--planner", planner)
    lines = printed(out)
    names = {"rrtconnectbackoff": "RRTConnectBackoff", "lazyprmheaviest": "LazyPRMheaviest"}
    assert [line.split()[0] for line in lines] == [
        f"{names[planner]}[prefilter]",
        f"{names[planner]}[euclidean]",
    ]
    for line in lines:
        assert int(line.split("checks")[0].split()[-1]) > 0  # the validator was asked


def test_lshape_example_compares_two_metrics():
    out = run("plan_lshape_window.py", "--time", "1")
    assert [line.split()[0] for line in printed(out)] == [
        "RRTConnect[euclidean]",
        "RRTConnect[sv]",
    ]


def test_panda_example_prints_a_status_and_its_counters():
    out = run("plan_panda_table.py", "--time", "1")
    status, counters = printed(out)
    assert "solution" in status
    assert "collision_checks" in counters
