""":func:`run_benchmark`: a benchmark's folder, its problems run here or on a cluster, its database.

The problems are read and checked first; the folder records the settings and keeps every
finished problem's log; the problems not yet finished run through the serial runner
(:mod:`.serial`) or the cluster runner (:mod:`.cluster`); the database is made from every
finished log, in the problems' order.
"""

from __future__ import annotations

import json
import os
from contextlib import ExitStack
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .._dask import connect, local_cluster
from ..errors import PlanningError
from ..robots import Robot, RobotSpec, load_robot
from .cluster import run_on_cluster
from .problems import BenchmarkProblem, FailedProblem, SkippedProblem, read_problems
from .serial import run_serially
from .settings import BenchmarkSettings
from .task import network

if TYPE_CHECKING:
    from distributed import Client


@dataclass
class BenchmarkRun:
    """What :func:`run_benchmark` did.

    Attributes:
        database: the Planner Arena database of every finished problem.
        logs: the ``.log`` file of each finished problem, in the order of the problems.
        resumed: the problems whose complete log was already there (not run again).
        skipped: the problems refused by validation (``skip_invalid``); also listed in
            ``OUT/skipped.json``.
        failed: the problems that failed for good on a Dask cluster (``scheduler`` or
            ``workers``); also listed in ``OUT/failed.json``. The same call run again
            runs them again.
        workers: how many problems ran at a time: 1 in this process, else the cluster's
            worker processes when the problems were submitted.
        network: whether the settings' SV′ network was loaded (a robot that ships none
            runs metrics that need none, and its runs record no path SV′).
    """

    database: Path
    logs: list[Path] = field(default_factory=list)
    resumed: list[str] = field(default_factory=list)
    skipped: list[SkippedProblem] = field(default_factory=list)
    failed: list[FailedProblem] = field(default_factory=list)
    workers: int = 1
    network: bool = True


def run_benchmark(
    robot: str | RobotSpec | Robot,
    settings: BenchmarkSettings,
    *,
    out: str | Path,
    progress: bool = True,
    skip_invalid: bool = False,
    allow_changed_robot: bool = False,
    scheduler: str | Client | None = None,
    workers: int | None = None,
    scheduler_timeout: float = 5.0,
) -> BenchmarkRun:
    """Benchmark every planner x metric of ``settings`` on every problem; returns what ran.

    ``robot`` is a built-in name, a URDF path, a :class:`~sv_planning.robots.RobotSpec`
    or a loaded :class:`~sv_planning.robots.Robot`; logs and database are named by the
    robot's name. ``out`` is the folder of the logs and the database. ``progress`` shows
    OMPL's progress (one bar per problem; on a cluster, one for all). ``allow_changed_robot``
    accepts a checkpoint whose robot's files hashed otherwise
    (:func:`~sv_planning.planning.factories.load_model`).

    Every problem is read and checked first (:func:`read_problems`): a refused one stops
    the benchmark before anything is planned, with each refused file and its reason, unless
    ``skip_invalid`` runs the rest (the refused ones go to ``OUT/skipped.json``). Each
    problem's log is written whole or not at all, and the database always holds every
    finished problem, also when a later one fails or the run is interrupted. Run again with
    the same settings into the same ``out``, it resumes: problems whose log is there are not
    run again (``OUT/benchmark.json`` records the settings; other settings are refused).

    Every problem runs on one thread (:func:`~sv_planning.benchmarking.one_thread`), one
    planner at a time. By default the problems run one after another in this process.
    ``workers`` (> 1) starts a Dask ``LocalCluster`` of that many one-thread worker
    processes, and ``scheduler`` (an address such as ``"tcp://host:8786"`` or a
    ``distributed.Client``; needs the ``sv-planning[dask]`` extra) uses a running cluster:
    each problem's ``ompl.tools.Benchmark`` is one task whose worker returns the log's
    text, and this process writes the logs and the database as above, so the runs are
    those of the serial benchmark (the same :func:`~sv_planning.benchmarking.run_seed`
    samples) and the workers need no shared filesystem (only the robot's files and a
    checkpoint folder ``model`` at the same paths). A task whose worker dies is run again
    on another; a problem that fails on every attempt is listed in
    :attr:`BenchmarkRun.failed` with its reason while the rest finish. Use no more workers
    on a host than it has cores: a time-limited run that shares a core solves less. Each
    experiment records ``workers`` (problems running at a time) and ``host`` (where it
    ran).

    Raises:
        PlanningError: settings that are not :class:`BenchmarkSettings`, refused problems
            (without ``skip_invalid``), ``out`` holding a benchmark made with other
            settings, both ``scheduler`` and ``workers``, workers that are not a positive
            integer, Dask missing, or a scheduler that does not answer within
            ``scheduler_timeout`` seconds.
    """
    if not isinstance(settings, BenchmarkSettings):
        raise PlanningError(f"settings must be a BenchmarkSettings, got {type(settings).__name__}")
    _check_backend(scheduler, workers)
    robot = robot if isinstance(robot, Robot) else load_robot(robot)
    model = network(robot, settings, allow_changed_robot)
    todo, refused = read_problems(robot, list(settings.scenes), settings.seed, settings.problems)
    if refused and not skip_invalid:
        lines = "\n".join(f"  {r.source}: {r.reason}" for r in refused)
        raise PlanningError(
            f"{len(refused)} of {len(todo) + len(refused)} problem(s) refused, nothing was "
            f"planned (--skip-invalid runs the rest):\n{lines}"
        )
    with ExitStack() as stack:
        client = None
        if scheduler is not None:
            client = stack.enter_context(
                connect(scheduler, scheduler_timeout, "benchmarking", PlanningError)
            )
        elif (workers or 1) > 1:
            client = stack.enter_context(local_cluster(int(workers), "benchmarking", PlanningError))
        folder = _Folder(Path(out), robot, settings, refused)
        folder.result.network = model is not None
        return folder.run(todo, model, client, allow_changed_robot, progress)


def _check_backend(scheduler, workers) -> None:
    if scheduler is not None and workers is not None:
        raise PlanningError(
            f"workers={workers!r} starts local processes; with scheduler={scheduler!r} the "
            "cluster's workers plan: pass one of the two"
        )
    if workers is not None and not (isinstance(workers, (int, np.integer)) and workers >= 1):
        raise PlanningError(f"workers must be a positive integer, got {workers!r}")


class _Folder:
    """The folder ``out`` of one benchmark: its settings, logs, lists and database."""

    def __init__(self, out: Path, robot: Robot, settings: BenchmarkSettings, refused):
        out.mkdir(parents=True, exist_ok=True)
        # with the robot's content hash: a folder made for changed files is refused
        _claim(out, {"robot": robot.spec.to_dict(), **settings.record()})
        skipped_file = out / "skipped.json"
        if refused:
            _write_atomic(skipped_file, json.dumps([asdict(r) for r in refused], indent=1) + "\n")
        else:
            skipped_file.unlink(missing_ok=True)
        self.failed_file = out / "failed.json"
        self.failed_file.unlink(missing_ok=True)  # what failed before runs again
        self.out, self.robot, self.settings = out, robot, settings
        self.result = BenchmarkRun(out / f"{robot.name}.db", skipped=refused)

    def log_of(self, item: BenchmarkProblem) -> Path:
        return self.out / f"{self.robot.name}-{item.name}.log"

    def run(self, todo, model, client, allow_changed_robot, progress) -> BenchmarkRun:
        """Run the problems of ``todo`` whose log is not here yet; write the database."""
        from ompl import util as ou

        ou.setLogLevel(ou.LOG_ERROR)
        result = self.result
        finished: dict[str, Path] = {}
        pending = []
        for item in todo:
            if self.log_of(item).is_file():  # written whole, by an earlier run with these settings
                result.resumed.append(item.name)
                finished[item.name] = self.log_of(item)
            else:
                pending.append(item)
        try:
            if client is None:
                for item in run_serially(
                    pending, self.robot, model, self.settings, self.log_of, progress
                ):
                    finished[item.name] = self.log_of(item)
            else:
                self._run_on(client, pending, allow_changed_robot, progress, finished)
        finally:
            # in the order of the problems, whatever order the cluster finished them in
            result.logs = [finished[item.name] for item in todo if item.name in finished]
            self._write_database(result.logs)
            if result.failed:
                failures = [asdict(f) for f in result.failed]
                _write_atomic(self.failed_file, json.dumps(failures, indent=1) + "\n")
        return result

    def _run_on(self, client, pending, allow_changed_robot, progress, finished) -> None:
        tasks = run_on_cluster(
            client, self.robot, self.settings, allow_changed_robot, pending, progress
        )
        self.result.workers = tasks.workers
        results = tasks.results()
        try:
            for item, text, reason in results:
                if reason is not None:
                    self.result.failed.append(FailedProblem(item.source, item.name, reason))
                    continue
                _write_atomic(self.log_of(item), text)
                finished[item.name] = self.log_of(item)
        finally:
            results.close()  # cancel the cluster's tasks now, not at garbage collection

    def _write_database(self, logs: list[Path]) -> None:
        if not logs:
            return
        from ompl import _benchmark_statistics as stats

        database = self.result.database
        partial = database.with_suffix(".db.partial")
        partial.unlink(missing_ok=True)
        stats.readBenchmarkLog(str(partial), [str(f) for f in logs], moveitformat=False)
        os.replace(partial, database)


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_suffix(path.suffix + ".partial")
    tmp.write_text(text)
    os.replace(tmp, path)


def _claim(out: Path, settings: dict) -> None:
    """Record the benchmark's settings in ``out``, or refuse a folder made with others."""
    path = out / "benchmark.json"
    settings = json.loads(json.dumps(settings))  # as they read back
    if path.is_file():
        try:
            old = json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            raise PlanningError(
                f"{path} is unreadable ({exc}); remove it or use another --out"
            ) from None
        diff = {k: (old.get(k), v) for k, v in settings.items() if old.get(k) != v}
        if diff:
            parts = "; ".join(f"{k}: {a!r} there, {b!r} now" for k, (a, b) in diff.items())
            raise PlanningError(
                f"{out} holds a benchmark made with other settings ({parts}); "
                "use another --out, or remove its files to start afresh"
            )
        return
    _write_atomic(path, json.dumps(settings, indent=1) + "\n")
