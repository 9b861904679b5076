"""The README's example runs as printed, so the first code a user copies cannot drift."""

import re
import subprocess
import sys
from pathlib import Path

README = Path(__file__).parents[1] / "README.md"

# the planner stops on an iteration count instead of the example's 5 s, and OMPL's RNG is
# seeded, so the outcome is the same on every machine
WRAPPER = """
import runpy, sys
from ompl import base as ob
from ompl import util as ou
from sv_planning.planning.planner import MetricPlanner
ou.RNG.setSeed(1)
ou.setLogLevel(ou.LOG_WARN)
solve = MetricPlanner.solve
def by_count(self, ptc):
    return solve(self, ob.PlannerTerminationCondition(
        lambda: self.counters["iterations"] >= 20000))
MetricPlanner.solve = by_count
runpy.run_path(sys.argv[1], run_name="__main__")
"""


def python_blocks(text: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_the_readme_example_plans(tmp_path):
    blocks = python_blocks(README.read_text())
    assert len(blocks) == 1, "the README shows one Python example"
    code = blocks[0]
    assert len([line for line in code.splitlines() if line.strip()]) <= 10
    script = tmp_path / "example.py"
    script.write_text(code)
    proc = subprocess.run(
        [sys.executable, "-c", WRAPPER, str(script)], capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    waypoints, _, counters = proc.stdout.strip().partition(" waypoints; ")
    assert int(waypoints) >= 2
    assert "'collision_checks'" in counters and "'iterations'" in counters
