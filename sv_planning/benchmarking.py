"""``sv-planning benchmark``: our planners with each metric, through ``ompl.tools.Benchmark``.

For every scene, one ``ot.Benchmark`` runs our PRM / RRT / RRT-Connect with each metric,
beside OMPL's own C++ PRM and RRT-Connect with Euclidean distance as the reference, with
the experiment parameters ``robot``, ``scene`` and ``seed``. Our planners' counters
(collision checks, local-planner attempts and failures, metric calls and time) and the
solution path's SV′ join OMPL's per-run properties in the ``.log`` files, which
``ompl_benchmark_statistics`` turns into one SQLite database that Planner Arena opens.
"""

from __future__ import annotations

import sqlite3
from pathlib import Path

import numpy as np

from .learn.checkpoint import load_pretrained
from .robots import load_robot

METRICS = ("sv", "euclidean", "prefilter")
PLANNERS = ("prm", "rrt", "rrtconnect")


def run_benchmark(
    robot_name: str,
    scenes: list[str],
    planners: list[str],
    metrics: list[str],
    time_limit: float,
    runs: int,
    out: str | Path,
    seed: int = 0,
    progress: bool = True,
    reference: bool = True,
) -> Path:
    """Benchmark every planner x metric on every scene; returns the database path.

    ``scenes`` holds generated scene names or MotionBenchMaker-style problem folders.
    """
    from ompl import _benchmark_statistics as stats
    from ompl import geometric as og
    from ompl import tools as ot
    from ompl import util as ou

    from .errors import PlanningError
    from .planning import (
        EuclideanDistance,
        PrefilterDistance,
        PropertyRecorder,
        SVDistance,
        generate_problem,
        make_planner,
        make_setup,
        path_sv,
    )

    for name in planners:
        if name not in PLANNERS:
            raise PlanningError(f"unknown planner {name!r}: expected {', '.join(PLANNERS)}")
    for name in metrics:
        if name not in METRICS:
            raise PlanningError(f"unknown metric {name!r}: expected {', '.join(METRICS)}")
    ou.setLogLevel(ou.LOG_ERROR)
    ou.RNG.setSeed(seed + 1)
    robot = load_robot(robot_name)
    model = load_pretrained(robot, "fast")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    logs = []
    for scene, problem in _problems(robot, scenes, seed, generate_problem):
        ss = make_setup(robot, problem.scene, start=problem.start, goal=problem.goal)
        si = ss.getSpaceInformation()
        bench = ot.Benchmark(ss, f"{robot.name}-{scene}")
        bench.addExperimentParameter("robot", "STRING", robot.name)
        bench.addExperimentParameter("scene", "STRING", scene)
        bench.addExperimentParameter("seed", "INTEGER", str(seed))
        for metric_name in metrics:
            for planner in planners:
                if metric_name == "euclidean":
                    metric = EuclideanDistance(robot.dof)
                elif metric_name == "sv":
                    metric = SVDistance(model, robot)
                else:
                    metric = PrefilterDistance(model, robot=robot, seed=seed)
                # no per-planner seed: each run draws from OMPL's RNG, seeded once above, so
                # runs differ from one another and the whole benchmark is reproducible
                bench.addPlanner(make_planner(planner, si, metric))
        if reference:
            bench.addPlanner(og.PRM(si))
            bench.addPlanner(og.RRTConnect(si))

        hook: dict = {}

        def add_path_sv(planner, run, hook=hook):
            recorded = hook["recorder"].runs.get(planner.getName())
            solution = getattr(planner, "last_solution", None)
            if recorded and solution is not None and not solution[1]:
                recorded[-1]["path sv REAL"] = f"{path_sv(model, solution[0]):.6f}"

        hook["recorder"] = recorder = PropertyRecorder(bench, then=add_path_sv)
        request = ot.Request(float(time_limit), 4096.0, int(runs))
        request.displayProgress = progress
        request.saveConsoleOutput = False
        bench.benchmark(request)
        log = out / f"{robot.name}-{scene}.log"
        bench.saveResultsToFile(str(log))
        recorder.merge(log)
        logs.append(str(log))
    db = out / f"{robot.name}.db"
    db.unlink(missing_ok=True)
    stats.readBenchmarkLog(str(db), logs, moveitformat=False)
    return db


def _problems(robot, scenes, seed, generate_problem):
    """(name, PlanningProblem) for each entry of ``scenes``.

    An entry is a generated scene's name, or a folder laid out as MotionBenchMaker does:
    ``sceneNNNN.yaml`` (MoveIt PlanningScene) beside ``requestNNNN.yaml``
    (MotionPlanRequest), one problem per pair.
    """
    from .errors import SceneError
    from .planning import PlanningProblem, read_request, read_scene

    for entry in scenes:
        folder = Path(entry)
        if not folder.is_dir():
            yield entry, generate_problem(robot, entry, seed=seed)
            continue
        pairs = sorted(folder.glob("scene*.yaml"))
        if not pairs:
            raise SceneError(f"{folder} holds no sceneNNNN.yaml files")
        for scene_file in pairs:
            number = scene_file.stem.removeprefix("scene")
            request = folder / f"request{number}.yaml"
            if not request.is_file():
                raise SceneError(f"{scene_file} has no {request.name} beside it")
            start, goal = read_request(request, robot)
            problem = PlanningProblem(read_scene(scene_file), start, goal, robot.name)
            yield f"{folder.name}{number}", problem


def summary(db: str | Path) -> list[dict]:
    """Per experiment and planner: success, time quartiles, checks, failures, path size."""
    con = sqlite3.connect(str(db))
    cols = {r[1] for r in con.execute("pragma table_info(runs)")}
    pick = [
        c
        for c in ("collision_checks", "local_planner_attempts", "local_planner_failures", "path_sv")
        if c in cols
    ]
    query = (
        "select e.name, p.name, r.solved, r.time, r.solution_length"
        + "".join(f", r.{c}" for c in pick)
        + " from runs r join experiments e on r.experimentid = e.id"
        " join plannerConfigs p on r.plannerid = p.id"
    )
    groups: dict[tuple[str, str], list] = {}
    for row in con.execute(query):
        groups.setdefault((row[0], row[1].removeprefix("geometric_")), []).append(row[2:])
    out = []
    for (experiment, planner), rows in sorted(groups.items()):
        solved = [r for r in rows if r[0]]
        entry = {
            "experiment": experiment,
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


def plot(db: str | Path, path: str | Path) -> Path:
    """Box plots of the time to solution of each planner, one panel per experiment."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    con = sqlite3.connect(str(db))
    rows = con.execute(
        "select e.name, p.name, r.time, r.solved from runs r join experiments e on "
        "r.experimentid = e.id join plannerConfigs p on r.plannerid = p.id"
    ).fetchall()
    experiments = sorted({r[0] for r in rows})
    fig, axes = plt.subplots(
        1, len(experiments), figsize=(6 * len(experiments), 4.5), squeeze=False
    )
    for ax, exp in zip(axes[0], experiments):
        names = sorted({r[1] for r in rows if r[0] == exp})
        data = [
            [r[2] for r in rows if r[0] == exp and r[1] == n and r[3]] or [np.nan] for n in names
        ]
        ax.boxplot(data, tick_labels=[n.removeprefix("geometric_") for n in names])
        ax.set_yscale("log")
        ax.set_title(f"{exp}: time to solution (s)")
        ax.tick_params(axis="x", rotation=60)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
