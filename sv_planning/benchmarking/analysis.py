"""What a benchmark's database says: per-run rows, the summary table, success over time."""

from __future__ import annotations

import sqlite3
from pathlib import Path

import numpy as np


def read_runs(con: sqlite3.Connection, extra: list[str]) -> list[tuple]:
    """(scene, planner, solved, time, length, *extra) of every run.

    The scene is the experiment's ``scene`` parameter (its name in databases without one).
    OMPL's statistics script writes no ``solution_length`` column when no run found a path.
    """
    ecols = {r[1] for r in con.execute("pragma table_info(experiments)")}
    rcols = {r[1] for r in con.execute("pragma table_info(runs)")}
    scene = "e.scene" if "scene" in ecols else "e.name"
    length = "r.solution_length" if "solution_length" in rcols else "NULL"
    query = (
        f"select {scene}, p.name, r.solved, r.time, {length}"
        + "".join(f", r.{c}" for c in extra)
        + " from runs r join experiments e on r.experimentid = e.id"
        " join plannerConfigs p on r.plannerid = p.id"
    )
    return [(row[0], row[1].removeprefix("geometric_"), *row[2:]) for row in con.execute(query)]


def summary(db: str | Path) -> list[dict]:
    """Per scene and planner: success, time quartiles, checks, failures, path size.

    Runs of every problem of a scene are pooled; times, lengths and checks are over the
    solved runs.
    """
    con = sqlite3.connect(str(db))
    cols = {r[1] for r in con.execute("pragma table_info(runs)")}
    pick = [
        c
        for c in ("collision_checks", "local_planner_attempts", "local_planner_failures", "path_sv")
        if c in cols
    ]
    groups: dict[tuple[str, str], list] = {}
    for row in read_runs(con, pick):
        groups.setdefault((row[0], row[1]), []).append(row[2:])
    out = []
    for (scene, planner), rows in sorted(groups.items()):
        solved = [r for r in rows if r[0]]
        entry = {
            "scene": scene,
            "planner": planner,
            "runs": len(rows),
            "solved": len(solved),
        }
        if solved:
            t = np.array([r[1] for r in solved], dtype=float)
            entry.update(
                time_q1=float(np.quantile(t, 0.25)),
                time_median=float(np.median(t)),
                time_q3=float(np.quantile(t, 0.75)),
                path_length=float(np.median([r[2] for r in solved])),
            )
            extra = {c: [r[3 + k] for r in solved] for k, c in enumerate(pick)}
            if extra.get("collision_checks") and all(
                v is not None for v in extra["collision_checks"]
            ):
                entry["checks_per_solved"] = float(np.mean(extra["collision_checks"]))
            att = extra.get("local_planner_attempts")
            if att and all(v is not None for v in att) and sum(att):
                entry["local_failure_fraction"] = float(
                    sum(extra["local_planner_failures"]) / sum(att)
                )
            svs = [v for v in extra.get("path_sv", []) if v is not None]
            if svs:
                entry["path_sv"] = float(np.median(svs))
        out.append(entry)
    return out


def success_curve(times, grid: np.ndarray) -> np.ndarray:
    """The share of runs solved by each time of ``grid``: ``times`` of solved runs, inf else."""
    t = np.sort(np.asarray(times, dtype=float))
    return np.searchsorted(t, grid, side="right") / len(t)


def success_curves(db: str | Path) -> dict[str, dict[str, tuple[np.ndarray, np.ndarray]]]:
    """Per scene and planner, the share of runs solved by each time: (times, shares).

    A run counts from the moment it found its solution; unsolved runs never count, so a
    curve ends at the planner's success rate within the time limit.
    """
    con = sqlite3.connect(str(db))
    limit = max((r[0] for r in con.execute("select timelimit from experiments")), default=1.0)
    runs = read_runs(con, [])
    # a run may finish a little past the limit; the curves reach its success all the same
    last = max([float(limit)] + [r[3] for r in runs if r[2]])
    grid = np.linspace(0.0, last, 201)
    curves: dict[str, dict[str, tuple[np.ndarray, np.ndarray]]] = {}
    groups: dict[tuple[str, str], list] = {}
    for scene, planner, solved, time, *_ in runs:
        groups.setdefault((scene, planner), []).append(time if solved else np.inf)
    for (scene, planner), times in sorted(groups.items()):
        curves.setdefault(scene, {})[planner] = (grid, success_curve(times, grid))
    return curves
