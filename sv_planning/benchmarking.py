"""``sv-planning benchmark``: our planners with each metric, through ``ompl.tools.Benchmark``.

For every problem, one ``ot.Benchmark`` runs our PRM / Lazy PRM / RRT / RRT-Connect with each
metric, beside OMPL's own C++ PRM and RRT-Connect with Euclidean distance as the reference
(OMPL 2.0.1's Python bindings have no ``LazyPRM``), with
the experiment parameters ``robot``, ``scene`` and ``problem_seed``. A generated scene gives
``problems`` problems (seeds ``seed``, ``seed + 1``, ...), a MotionBenchMaker folder one per
scene and request file; the summary and the plots pool the problems of each scene.
Run ``r`` of each of our planners on a problem draws its samples from the same seed,
:func:`run_seed`, whatever its metric (common random numbers: metrics are compared on the
same samples, which takes the sampling luck out of their paired differences).
Our planners' counters (collision checks, local-planner attempts and failures, metric calls
and time, the sampler seed) and the solution path's SV′ join OMPL's per-run properties in
the ``.log`` files, which ``ompl_benchmark_statistics`` turns into one SQLite database
that Planner Arena opens. The problems run one after another in this process, or as one
Dask task each on a ``LocalCluster`` (``workers``) or a running cluster (``scheduler``; see
:mod:`sv_planning._benchmark_dask`), with the same runs and files; the experiment
parameters ``workers`` and ``host`` say how many ran at a time and where.
"""

from __future__ import annotations

import json
import os
import socket
import sqlite3
import warnings
import zlib
from contextlib import ExitStack, contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ._warn import warn
from .learn.checkpoint import load_pretrained
from .robots import Robot, RobotSpec, load_robot
from .robots.robot import BoundsWarning

if TYPE_CHECKING:
    from distributed import Client

METRICS = ("sv", "euclidean", "prefilter", "embedding", "prefilter-embedding")


def machine() -> str:
    """The CPU's model name and core count, for the headers of benchmark tables."""
    import os
    import platform

    name = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            lines = [line for line in f if line.startswith("model name")]
        name = lines[0].split(":", 1)[1].strip()
    except (OSError, IndexError):
        pass
    return f"{name}, {os.cpu_count()} cores"


PLANNERS = (
    "prm", "prmcomponents", "lazyprm", "lazyprmheaviest", "rrt", "rrtretry", "rrtconnect",
    "rrtconnectbackoff",
)  # fmt: skip


def validator_name(ss) -> str:
    """How a setup checks motions, e.g. ``"C-space 0.005"`` or ``"workspace 0.07 m"``."""
    if ss.motion_validator is not None:
        return f"workspace {ss.motion_validator.resolution:g} m"
    return f"C-space {ss.getSpaceInformation().getStateValidityCheckingResolution():g}"


#: Planners that take a ``range`` (their longest step).
TREE_PLANNERS = ("rrt", "rrtretry", "rrtconnect", "rrtconnectbackoff")


def tree_range(spec: str | float | None, si=None) -> tuple[str, float | None]:
    """The tree planners' longest step: ``(spec, C-space length)``.

    ``spec`` is a C-space length (``"1.3"``) or a share of ``si``'s maximum extent
    (``"10%"``); None is OMPL's default, ``"20%"``. Without ``si`` a share's length is None
    (the spec is only checked).

    Raises:
        PlanningError: not a positive finite length or share.
    """
    from .errors import PlanningError

    text = "20%" if spec is None else str(spec).strip()
    try:
        value = float(text.removesuffix("%"))
    except ValueError:
        value = float("nan")
    if not (np.isfinite(value) and value > 0):
        raise PlanningError(
            f"range must be a positive C-space length or a share such as '10%', got {spec!r}"
        )
    if not text.endswith("%"):
        return f"{value:g}", value
    return f"{value:g}%", value / 100 * si.getMaximumExtent() if si is not None else None


def load_model(robot, model: str, allow_changed_robot: bool = False):
    """The network ``model`` names: a checkpoint folder, else a pretrained variant.

    A folder may hold a pairwise SV′ network (:class:`~sv_planning.learn.SVModel`) or an
    embedding (:class:`~sv_planning.learn.embed_model.EmbedModel`, from ``train --recipe embed``:
    the metric of ``embedding``). ``allow_changed_robot`` accepts a checkpoint whose
    robot's files hashed otherwise (see :meth:`~sv_planning.learn.SVModel.load`).

    Raises:
        CheckpointError: no such variant, or a checkpoint for another robot.
    """
    path = Path(model)
    if path.is_dir():
        from .learn.checkpoint import load_checkpoint

        return load_checkpoint(path, robot, allow_changed_robot=allow_changed_robot)
    return load_pretrained(robot, model, allow_changed_robot=allow_changed_robot)


def make_metric(name: str, robot, model=None, seed: int = 0, width: int | None = None):
    """The metric ``plan --metric`` and ``benchmark --metrics`` name, for ``robot``.

    ``sv``: SV′ of the pairwise ``model``; ``euclidean``; ``prefilter``: ``model`` ranking
    the candidates of a fitted weighted Euclidean distance; ``embedding``: SV′ of
    ``model`` when it is an embedding, else of the pretrained ``models/ROBOT/embed`` (φ
    cached per node); ``prefilter-embedding``: ``model`` ranking the candidates of the
    pretrained embedding.

    Raises:
        PlanningError: an unknown name, a pairwise metric with an embedding for ``model``,
            or ``embedding`` for a robot that ships no embedding and no embedding given.
    """
    from .errors import PlanningError
    from .learn.checkpoint import CheckpointError
    from .learn.embed_model import EmbedModel
    from .planning import EmbeddingDistance, EuclideanDistance, PrefilterDistance, SVDistance
    from .planning.prefilter import EMBED_WIDTH, WIDTH

    embedded = isinstance(model, EmbedModel)
    if embedded and name in ("sv", "prefilter", "prefilter-embedding"):
        where = model.path or "the model"
        raise PlanningError(
            f"the {name} metric needs a pairwise SV′ network, and {where} is a swept-volume "
            "embedding: use the embedding metric with it, or give a pairwise network"
        )

    if name == "euclidean":
        return EuclideanDistance(robot.dof)
    if name == "sv":
        return SVDistance(model, robot)
    if name == "prefilter":
        return PrefilterDistance(model, width=width or WIDTH, robot=robot, seed=seed)
    if name in ("embedding", "prefilter-embedding"):
        try:
            embedding = model if embedded else load_pretrained(robot, "embed")
        except CheckpointError as exc:
            raise PlanningError(
                f"{exc}; for a robot of your own, train an embedding (sv-planning train "
                "--recipe embed ... --out DIR) and give its folder as the model (--model DIR), "
                "or choose another metric"
            ) from exc
        if name == "embedding":
            return EmbeddingDistance(embedding, robot)
        return PrefilterDistance(
            model, width=width or EMBED_WIDTH, robot=robot, embedding=embedding
        )
    raise PlanningError(f"unknown metric {name!r}: expected {', '.join(METRICS)}")


def run_seed(problem: str, run: int) -> int:
    """The sampler seed of run ``run`` of every one of our planners on ``problem``.

    ``problem`` names it stably: ``SCENE-SEED`` for a generated problem (however many
    problems the benchmark asks for), the file stem for a MotionBenchMaker one.
    """
    key = zlib.crc32(problem.encode())
    return int(np.random.SeedSequence([key, int(run)]).generate_state(1)[0])


@dataclass(frozen=True)
class BenchmarkProblem:
    """One problem of a benchmark, read and checked before anything is planned.

    Attributes:
        scene: the scene's name (a generated scene, or the MotionBenchMaker folder's).
        name: the problem's name in the log file and the database's experiments.
        seed: the generated problem's seed (the benchmark's seed for a file).
        key: its stable name for :func:`run_seed`.
        problem: the scene, start and goal.
        source: where it came from: ``SCENE seed S`` or the scene file's path.
    """

    scene: str
    name: str
    seed: int
    key: str
    problem: object
    source: str


@dataclass(frozen=True)
class SkippedProblem:
    """A problem refused by :func:`read_problems`: where it came from, and why."""

    source: str
    reason: str


@dataclass(frozen=True)
class FailedProblem:
    """A problem that failed for good on a Dask cluster: where it came from, and why.

    Attributes:
        source: ``SCENE seed S`` or the scene file's path, as in :class:`BenchmarkProblem`.
        name: the problem's name (its log would be ``OUT/ROBOT-NAME.log``).
        reason: the exception it raised on every attempt, or that its worker kept dying.
    """

    source: str
    name: str
    reason: str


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
    """

    database: Path
    logs: list[Path] = field(default_factory=list)
    resumed: list[str] = field(default_factory=list)
    skipped: list[SkippedProblem] = field(default_factory=list)
    failed: list[FailedProblem] = field(default_factory=list)
    workers: int = 1


@dataclass(frozen=True)
class _Settings:
    """What every problem of one benchmark runs: sent to the Dask workers with each problem."""

    planners: tuple[str, ...]
    metrics: tuple[str, ...]
    time_limit: float
    runs: int
    seed: int
    reference: bool
    workspace_resolution: float | None
    planner_range: str | float | None
    model_name: str


@contextmanager
def one_thread():
    """Run the enclosed code on one thread: BLAS and OpenMP pools and torch's intra-op pool.

    A time-limited run must get one core, the same in this process as on a Dask worker
    (which also gets its ``*_NUM_THREADS`` variables from Dask's nanny); the earlier limits
    are restored on exit.
    """
    import torch
    from threadpoolctl import threadpool_limits

    before = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        with threadpool_limits(limits=1):
            yield
    finally:
        torch.set_num_threads(before)


def read_problems(
    robot, scenes: list[str], seed: int = 0, problems: int = 1
) -> tuple[list[BenchmarkProblem], list[SkippedProblem]]:
    """Read and check every problem of ``scenes``; nothing is planned.

    An entry of ``scenes`` is a generated scene's name (``problems`` problems, seeds from
    ``seed`` on) or a folder laid out as MotionBenchMaker does: ``sceneNNNN.yaml`` (MoveIt
    PlanningScene) beside ``requestNNNN.yaml`` (MotionPlanRequest), one problem per pair.
    A problem is refused, with its file and the reason, when its scene or request cannot be
    read, its start or goal lies outside the joint limits by more than
    :data:`~sv_planning.robots.robot.CLAMP_TOLERANCE` (closer ones are moved onto the limit
    with a warning), or its start or goal is in collision.

    Returns:
        The problems that passed, and the refused ones.

    Raises:
        SceneError: an entry that is neither a folder nor a generated scene's name, or a
            folder with no scene files.
    """
    from .errors import SceneError, SVPlanningError
    from .planning import PlanningProblem, generate_problem, read_request, read_scene
    from .planning.collision import CollisionChecker
    from .planning.generators import available_scenes

    good: list[BenchmarkProblem] = []
    bad: list[SkippedProblem] = []

    def check(problem):
        checker = CollisionChecker(robot, problem.scene)
        for what, q in (("start", problem.start), ("goal", problem.goal)):
            if not checker.is_valid(q):
                raise SceneError(f"the {what} is in collision")

    for entry in scenes:
        folder = Path(entry)
        if not folder.is_dir():
            if entry not in available_scenes(robot):
                raise SceneError(
                    f"{entry!r} is neither a problem folder nor a scene for {robot.name} "
                    f"(scenes: {', '.join(available_scenes(robot))})"
                )
            for k in range(problems):
                name = entry if problems == 1 else f"{entry}-{seed + k}"
                source = f"{entry} seed {seed + k}"
                try:
                    problem = generate_problem(robot, entry, seed=seed + k)
                    check(problem)
                except SVPlanningError as exc:
                    bad.append(SkippedProblem(source, str(exc)))
                    continue
                good.append(BenchmarkProblem(entry, name, seed + k, f"{entry}-{seed + k}",
                                             problem, source))  # fmt: skip
            continue
        pairs = sorted(folder.glob("scene*.yaml"))
        if not pairs:
            raise SceneError(f"{folder} holds no sceneNNNN.yaml files")
        for scene_file in pairs:
            number = scene_file.stem.removeprefix("scene")
            request = folder / f"request{number}.yaml"
            try:
                if not request.is_file():
                    raise SceneError(f"no {request.name} beside it")
                with warnings.catch_warnings(record=True) as moved:
                    warnings.simplefilter("always", BoundsWarning)
                    start, goal = read_request(request, robot)
                for w in moved:
                    warn(f"{request}: {w.message}", w.category)
                problem = PlanningProblem(read_scene(scene_file), start, goal, robot.name)
                check(problem)
            except SVPlanningError as exc:
                bad.append(SkippedProblem(str(scene_file), str(exc)))
                continue
            good.append(BenchmarkProblem(folder.name, f"{folder.name}{number}", seed,
                                         scene_file.stem, problem, str(scene_file)))  # fmt: skip
    return good, bad


def run_benchmark(
    robot_name: str | RobotSpec | Robot,
    scenes: list[str],
    planners: list[str],
    metrics: list[str],
    time_limit: float,
    runs: int,
    out: str | Path,
    seed: int = 0,
    progress: bool = True,
    reference: bool = True,
    problems: int = 1,
    workspace_resolution: float | None = None,
    planner_range: str | float | None = None,
    model: str = "fast",
    skip_invalid: bool = False,
    allow_changed_robot: bool = False,
    scheduler: str | Client | None = None,
    workers: int | None = None,
    scheduler_timeout: float = 5.0,
) -> BenchmarkRun:
    """Benchmark every planner x metric on every problem; returns what ran and where.

    ``robot_name`` is a built-in name, a URDF path, a :class:`~sv_planning.robots.RobotSpec`
    or a loaded :class:`~sv_planning.robots.Robot`; logs and database are named by the
    robot's name.

    ``scenes`` holds generated scene names (each giving ``problems`` problems, seeded
    ``seed``, ``seed + 1``, ...) or MotionBenchMaker-style problem folders.
    ``workspace_resolution`` (metres) checks motions with a
    :class:`~sv_planning.planning.WorkspaceMotionValidator` instead of OMPL's discrete
    validator; the experiment parameter ``motion_validator`` says which one ran.
    ``planner_range`` is RRT's and RRT-Connect's longest step (ours and OMPL's), a C-space length
    or a share of the maximum extent such as ``"10%"`` (:func:`tree_range`; default OMPL's
    20 %), recorded as the experiment parameter ``tree_range``. ``model`` is the SV′
    network: a pretrained variant of the robot's (``"fast"``, ``"fast1"``, ``"default"``) or
    a checkpoint folder, recorded as ``sv_model``; ``allow_changed_robot`` accepts a checkpoint
    whose robot's files hashed otherwise (:func:`load_model`).

    Every problem is read and checked first (:func:`read_problems`): a refused one stops
    the benchmark before anything is planned, with each refused file and its reason, unless
    ``skip_invalid`` runs the rest (the refused ones go to ``OUT/skipped.json``). Each
    problem's log is written whole or not at all, and the database always holds every
    finished problem, also when a later one fails or the run is interrupted. Run again with
    the same settings into the same ``out``, it resumes: problems whose log is there are not
    run again (``OUT/benchmark.json`` records the settings; other settings are refused).

    Every problem runs on one thread (:func:`one_thread`), one planner at a time. By default
    the problems run one after another in this process. ``workers`` (> 1) starts a Dask
    ``LocalCluster`` of that many one-thread worker processes, and ``scheduler`` (an address
    such as ``"tcp://host:8786"`` or a ``distributed.Client``; needs the ``sv-planning[dask]``
    extra) uses a running cluster: each problem's ``ompl.tools.Benchmark`` is one task
    whose worker returns the log's text, and this process writes the logs and the database
    as above, so the runs are those of the serial benchmark (the same :func:`run_seed`
    samples) and the workers need no shared filesystem (only the robot's files and a
    checkpoint folder ``model`` at the same paths). A task whose worker dies is run again
    on another; a problem that fails on every attempt is listed in
    :attr:`BenchmarkRun.failed` with its reason while the rest finish. Use no more workers
    on a host than it has cores: a time-limited run that shares a core solves less. Each
    experiment records ``workers`` (problems running at a time) and ``host`` (where it
    ran).

    Raises:
        PlanningError: an unknown planner or metric, bad counts, refused problems (without
            ``skip_invalid``), ``out`` holding a benchmark made with other settings, both
            ``scheduler`` and ``workers``, Dask missing, or a scheduler that does not answer
            within ``scheduler_timeout`` seconds.
    """
    from .errors import PlanningError

    for name in planners:
        if name not in PLANNERS:
            raise PlanningError(f"unknown planner {name!r}: expected {', '.join(PLANNERS)}")
    for name in metrics:
        if name not in METRICS:
            raise PlanningError(f"unknown metric {name!r}: expected {', '.join(METRICS)}")
    if problems < 1:
        raise PlanningError(f"problems must be >= 1, got {problems}")
    if not (isinstance(runs, (int, np.integer)) and runs >= 1):
        raise PlanningError(f"runs must be a positive integer, got {runs!r}")
    if not (np.isfinite(time_limit) and time_limit > 0):
        raise PlanningError(
            f"the time limit must be a positive number of seconds, got {time_limit}"
        )
    if scheduler is not None and workers is not None:
        raise PlanningError(
            f"workers={workers!r} starts local processes; with scheduler={scheduler!r} the "
            "cluster's workers plan: pass one of the two"
        )
    if workers is not None and not (isinstance(workers, (int, np.integer)) and workers >= 1):
        raise PlanningError(f"workers must be a positive integer, got {workers!r}")
    tree_range(planner_range)
    if workspace_resolution is not None:
        from .planning.motion import check_workspace_resolution

        check_workspace_resolution(workspace_resolution)
    robot = robot_name if isinstance(robot_name, Robot) else load_robot(robot_name)
    model_name = str(model)
    model = load_model(robot, model_name, allow_changed_robot)
    todo, refused = read_problems(robot, scenes, seed, problems)
    if refused and not skip_invalid:
        lines = "\n".join(f"  {r.source}: {r.reason}" for r in refused)
        raise PlanningError(
            f"{len(refused)} of {len(todo) + len(refused)} problem(s) refused, nothing was "
            f"planned (--skip-invalid runs the rest):\n{lines}"
        )
    with ExitStack() as stack:
        client = None
        if scheduler is not None or (workers or 1) > 1:
            from .learn import _dask

            client = stack.enter_context(
                _dask.connect(scheduler, scheduler_timeout, "benchmarking", PlanningError)
                if scheduler is not None
                else _dask.local_cluster(int(workers), "benchmarking", PlanningError)
            )
        return _run_benchmark(
            robot, model, model_name, todo, refused, scenes, planners, metrics, time_limit,
            runs, out, seed, progress, reference, problems, workspace_resolution,
            planner_range, allow_changed_robot, client,
        )  # fmt: skip


def _run_benchmark(
    robot, model, model_name, todo, refused, scenes, planners, metrics, time_limit, runs, out,
    seed, progress, reference, problems, workspace_resolution, planner_range,
    allow_changed_robot, client,
) -> BenchmarkRun:  # fmt: skip
    from ompl import _benchmark_statistics as stats
    from ompl import util as ou

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    settings = {
        "robot": robot.spec.to_dict(),  # with the content hash: changed files are refused
        "scenes": [str(s) for s in scenes], "planners": list(planners),
        "metrics": list(metrics), "time_limit": float(time_limit), "runs": int(runs),
        "seed": int(seed), "reference": bool(reference), "problems": int(problems),
        "workspace_resolution": workspace_resolution, "tree_range": planner_range,
        "sv_model": model_name,
    }  # fmt: skip
    _claim(out, settings)
    skipped_file = out / "skipped.json"
    if refused:
        _write_atomic(skipped_file, json.dumps([asdict(r) for r in refused], indent=1) + "\n")
    else:
        skipped_file.unlink(missing_ok=True)

    run_settings = _Settings(
        tuple(planners), tuple(metrics), float(time_limit), int(runs), int(seed),
        bool(reference), workspace_resolution, planner_range, model_name,
    )  # fmt: skip
    failed_file = out / "failed.json"
    failed_file.unlink(missing_ok=True)  # what failed before runs again

    ou.setLogLevel(ou.LOG_ERROR)
    if client is None:  # OMPL's C++ planners draw from it; on a cluster, each worker seeds its own
        ou.RNG.setSeed(seed + 1)
    result = BenchmarkRun(out / f"{robot.name}.db", skipped=refused)
    finished: dict[str, Path] = {}
    pending = []
    for item in todo:
        log = out / f"{robot.name}-{item.name}.log"
        if log.is_file():  # written whole, by an earlier run with these settings
            result.resumed.append(item.name)
            finished[item.name] = log
        else:
            pending.append(item)
    try:
        if client is None:
            for item in pending:
                log = out / f"{robot.name}-{item.name}.log"
                partial = log.with_suffix(".log.partial")
                _benchmark_problem(item, partial, robot, model, run_settings, progress, 1)
                os.replace(partial, log)
                finished[item.name] = log
        else:
            from ._benchmark_dask import run_on_cluster

            tasks = run_on_cluster(
                client, robot, run_settings, allow_changed_robot, pending, progress
            )
            result.workers = tasks.workers
            results = tasks.results()
            try:
                for item, text, reason in results:
                    if reason is not None:
                        result.failed.append(FailedProblem(item.source, item.name, reason))
                        continue
                    log = out / f"{robot.name}-{item.name}.log"
                    _write_atomic(log, text)
                    finished[item.name] = log
            finally:
                results.close()  # cancel the cluster's tasks now, not at garbage collection
    finally:
        # in the order of the problems, whatever order the cluster finished them in
        logs = [finished[item.name] for item in todo if item.name in finished]
        if logs:
            partial = result.database.with_suffix(".db.partial")
            partial.unlink(missing_ok=True)
            stats.readBenchmarkLog(str(partial), [str(f) for f in logs], moveitformat=False)
            os.replace(partial, result.database)
        if result.failed:
            failures = [asdict(f) for f in result.failed]
            _write_atomic(failed_file, json.dumps(failures, indent=1) + "\n")
    result.logs = logs
    return result


def _benchmark_problem(
    item: BenchmarkProblem, partial: Path, robot, model, settings: _Settings, progress: bool,
    workers: int,
) -> None:  # fmt: skip
    """Run one problem's ``ot.Benchmark`` on one thread and write its whole log to ``partial``.

    ``workers`` (the problems running at a time) is recorded as an experiment parameter,
    beside ``host``, this machine's name.
    """
    with one_thread():
        _benchmark_problem_now(item, partial, robot, model, settings, progress, workers)


def _benchmark_problem_now(item, partial, robot, model, settings, progress, workers) -> None:
    from ompl import geometric as og
    from ompl import tools as ot

    from .planning import (
        MetricPlanner,
        PropertyRecorder,
        make_planner,
        make_setup,
        path_sv,
    )

    problem = item.problem
    model_name, seed = settings.model_name, settings.seed
    ss = make_setup(
        robot,
        problem.scene,
        start=problem.start,
        goal=problem.goal,
        workspace_resolution=settings.workspace_resolution,
    )
    si = ss.getSpaceInformation()
    bench = ot.Benchmark(ss, f"{robot.name}-{item.name}")
    bench.addExperimentParameter("robot", "STRING", robot.name)
    bench.addExperimentParameter("scene", "STRING", item.scene)
    bench.addExperimentParameter("problem_seed", "INTEGER", str(item.seed))
    bench.addExperimentParameter("motion_validator", "STRING", validator_name(ss))
    range_spec, step = tree_range(settings.planner_range, si)
    bench.addExperimentParameter("tree_range", "STRING", range_spec)
    bench.addExperimentParameter("sv_model", "STRING", model_name)
    bench.addExperimentParameter("workers", "INTEGER", str(int(workers)))
    bench.addExperimentParameter("host", "STRING", socket.gethostname())
    for metric_name in settings.metrics:
        for planner in settings.planners:
            metric = make_metric(metric_name, robot, model, seed=seed)
            options = {"range": step} if planner in TREE_PLANNERS else {}
            bench.addPlanner(make_planner(planner, si, metric, **options))
    if settings.reference:
        bench.addPlanner(og.PRM(si))
        connect = og.RRTConnect(si)  # the bindings have no og.LazyPRM
        connect.setRange(step)
        bench.addPlanner(connect)

    hook: dict = {}

    def add_path_sv(planner, run, hook=hook):
        recorded = hook["recorder"].runs.get(planner.getName())
        solution = getattr(planner, "last_solution", None)
        if recorded and solution is not None and not solution[1]:
            recorded[-1]["path sv REAL"] = f"{path_sv(model, solution[0]):.6f}"

    hook["recorder"] = recorder = PropertyRecorder(bench, then=add_path_sv)
    # common random numbers: run r of every one of our planners on this problem draws
    # its samples from run_seed(problem, r), whatever its metric, so metrics are
    # compared on the same samples; OMPL's C++ planners draw from OMPL's RNG
    started: dict[str, int] = {}

    def same_samples(planner, key=item.key, started=started):
        if isinstance(planner, MetricPlanner):
            r = started[planner.getName()] = started.get(planner.getName(), -1) + 1
            planner.reseed(run_seed(key, r))

    bench.setPreRunEvent(same_samples)
    request = ot.Request(settings.time_limit, 4096.0, settings.runs)
    request.displayProgress = progress
    request.saveConsoleOutput = False
    bench.benchmark(request)
    bench.saveResultsToFile(str(partial))
    recorder.merge(partial)


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_suffix(path.suffix + ".partial")
    tmp.write_text(text)
    os.replace(tmp, path)


def _claim(out: Path, settings: dict) -> None:
    """Record the benchmark's settings in ``out``, or refuse a folder made with others."""
    from .errors import PlanningError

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


def _runs(con: sqlite3.Connection, extra: list[str]) -> list[tuple]:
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
    for row in _runs(con, pick):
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


def pyplot():
    """matplotlib.pyplot on the Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot(db: str | Path, path: str | Path) -> Path:
    """Box plots of the time to solution of each planner, one panel per scene."""
    plt = pyplot()
    con = sqlite3.connect(str(db))
    rows = _runs(con, [])
    scenes = sorted({r[0] for r in rows})
    fig, axes = plt.subplots(1, len(scenes), figsize=(6 * len(scenes), 4.5), squeeze=False)
    for ax, scene in zip(axes[0], scenes):
        names = sorted({r[1] for r in rows if r[0] == scene})
        data = [
            [r[3] for r in rows if r[0] == scene and r[1] == n and r[2]] or [np.nan] for n in names
        ]
        ax.boxplot(data, tick_labels=names)
        ax.set_yscale("log")
        ax.set_title(f"{scene}: time to solution (s)")
        ax.tick_params(axis="x", rotation=60)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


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
    runs = _runs(con, [])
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


#: One colour per planner in every success plot; the metric picks the line style.
PLANNER_COLOURS = {
    "PRM": "tab:blue",
    "PRMcomponents": "tab:purple",
    "LazyPRM": "tab:gray",
    "LazyPRMheaviest": "tab:brown",
    "RRT": "tab:orange",
    "RRTretry": "tab:red",
    "RRTConnect": "tab:green",
    "RRTConnectBackoff": "tab:olive",
}


def draw_success(ax, curves: dict[str, tuple[np.ndarray, np.ndarray]], title: str) -> None:
    """Draw ``{planner: (times, shares)}`` as step curves on ``ax``.

    Each planner keeps its colour; SV′ solid, Euclidean dashed, prefiltered SV′ dash-dot,
    OMPL's C++ planners dotted.
    """
    for planner, (t, share) in curves.items():
        base, _, metric = planner.partition("[")
        style = {"sv]": "-", "euclidean]": "--", "prefilter]": "-."}.get(metric, ":")
        ax.step(
            t, share, where="post", linestyle=style, color=PLANNER_COLOURS.get(base, "tab:gray"),
            label=planner if metric else f"{planner} (OMPL)",
        )  # fmt: skip
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("share of runs solved")
    ax.set_title(title)
    ax.grid(alpha=0.3)


def plot_success(db: str | Path, path: str | Path) -> Path:
    """Success over time (share of runs solved by time t), one panel per scene.

    Each planner keeps one colour; SV′ solid, Euclidean dashed, OMPL's C++ planners dotted.
    """
    plt = pyplot()
    curves = success_curves(db)
    scenes = sorted(curves)
    fig, axes = plt.subplots(1, len(scenes), figsize=(5 * len(scenes), 4), squeeze=False)
    for ax, scene in zip(axes[0], scenes):
        draw_success(ax, curves[scene], scene)
    axes[0][-1].legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
