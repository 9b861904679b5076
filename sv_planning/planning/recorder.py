"""Our planners' counters in ``ompl.tools.Benchmark`` logs.

OMPL's Benchmark copies a planner's ``PlannerData.properties`` into each run, but from Python
neither that map nor ``addPlannerProgressProperty`` is reachable, and the run properties a
post-run event receives are read-only (see :mod:`sv_planning.planning.planner`). The post-run
event does receive our planner object, so :class:`PropertyRecorder` reads
:meth:`MetricPlanner.properties` there and :meth:`PropertyRecorder.merge` writes them into
the saved log as ordinary run properties, which ``ompl_benchmark_statistics`` then loads into
its SQLite database like any other.
"""

from __future__ import annotations

import os
from pathlib import Path

from ompl import tools as ot

from .planner import MetricPlanner


class PropertyRecorder:
    """Collects our planners' properties after every Benchmark run.

    Args:
        benchmark: the ``ot.Benchmark``; this replaces its post-run event (pass your own as
            ``then`` to keep it).
        then: a post-run event to call after recording, ``(planner, run) -> None``.

    Attributes:
        runs: ``{planner name: [properties of run 0, run 1, ...]}``.
    """

    def __init__(self, benchmark: ot.Benchmark, then=None):
        self.runs: dict[str, list[dict[str, str]]] = {}
        self._then = then
        benchmark.setPostRunEvent(self._post_run)

    def _post_run(self, planner, run) -> None:
        if isinstance(planner, MetricPlanner):
            self.runs.setdefault(planner.getName(), []).append(planner.properties())
        if self._then is not None:
            self._then(planner, run)

    def merge(self, log: str | os.PathLike) -> Path:
        """Add the recorded properties to the runs of our planners in a saved log file."""
        path = Path(log)
        lines = path.read_text().splitlines()
        out: list[str] = []
        k = 0
        names = {f"geometric_{n}": n for n in self.runs} | {n: n for n in self.runs}
        while k < len(lines):
            line = lines[k]
            out.append(line)
            k += 1
            if line not in names or k >= len(lines):
                continue
            recorded = self.runs[names[line]]
            n_common = int(lines[k].split()[0])
            out.extend(lines[k : k + n_common + 1])
            k += n_common + 1
            n_props = int(lines[k].split()[0])
            props = lines[k + 1 : k + 1 + n_props]
            k += 1 + n_props
            n_runs = int(lines[k].split()[0])
            rows = [
                r.rstrip().rstrip(";").split("; ") if r.strip() else []
                for r in lines[k + 1 : k + 1 + n_runs]
            ]
            k += 1 + n_runs
            # every property any run recorded: one only some runs have (the path's SV,
            # for solved runs) must not be lost when the first run lacks it
            seen = dict.fromkeys(key for run in recorded for key in run)
            extra = [p for p in seen if p not in props]
            columns = props + extra
            out.append(f"{len(columns)} properties for each run")
            out.extend(columns)
            out.append(f"{n_runs} runs")
            for r, row in enumerate(rows):
                values = dict(zip(props, row))
                if r < len(recorded):
                    values.update(recorded[r])
                out.append("; ".join(values.get(c, "") for c in columns) + "; ")
        path.write_text("\n".join(out) + "\n")
        return path
