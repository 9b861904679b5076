"""The README's example runs as printed, so the first code a user copies cannot drift."""

import re
from pathlib import Path

from test_examples import run_by_count

README = Path(__file__).parents[1] / "README.md"


def python_blocks(text: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_the_readme_example_plans(tmp_path):
    blocks = python_blocks(README.read_text())
    assert len(blocks) == 1, "the README shows one Python example"
    code = blocks[0]
    assert len([line for line in code.splitlines() if line.strip()]) <= 10
    script = tmp_path / "example.py"
    script.write_text(code)
    out = run_by_count(script, 20000).strip().splitlines()[-1]
    waypoints, _, counters = out.partition(" waypoints; ")
    assert int(waypoints) >= 2
    assert "'collision_checks'" in counters and "'iterations'" in counters
