"""One problem's ``ompl.tools.Benchmark``, on one thread, into one log file.

What the serial runner (:mod:`.serial`) runs in this process and the cluster runner
(:mod:`.cluster`) on a worker, alike: every planner x metric of the
:class:`~sv_planning.benchmarking.BenchmarkSettings`, the experiment parameters, the
common random numbers of :func:`~sv_planning.benchmarking.run_seed`, and our planners'
counters and the path's SV′ merged into the log (:class:`~sv_planning.planning.PropertyRecorder`).
"""

from __future__ import annotations

import socket
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

from ..planning.factories import (
    TREE_PLANNERS,
    load_model,
    make_metric,
    tree_range,
    validator_name,
)
from ..planning.recorder import PropertyRecorder
from .problems import BenchmarkProblem, run_seed

if TYPE_CHECKING:
    from .settings import BenchmarkSettings


#: The metrics that cannot run without the settings' pairwise SV′ network.
NEED_A_NETWORK = ("sv", "prefilter", "prefilter-embedding")


def network(robot, settings: BenchmarkSettings, allow_changed_robot: bool = False):
    """The settings' SV′ network for ``robot``; None where there is none and nothing needs it.

    A body from a mesh benchmarked with Euclidean or SE(3) distance, or with an embedding
    of its own, ships no pairwise network: its runs then record no path SV′.

    Raises:
        CheckpointError: no such network while a metric of :data:`NEED_A_NETWORK` (or an
            embedding named by ``settings.model``) needs it, or one made for another robot.
    """
    from ..learn import CheckpointError

    try:
        return load_model(robot, settings.model, allow_changed_robot)
    except CheckpointError:
        if any(m in NEED_A_NETWORK for m in settings.metrics) or Path(settings.model).is_dir():
            raise
        return None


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


def benchmark_problem(
    item: BenchmarkProblem, log: Path, robot, model, settings: BenchmarkSettings,
    progress: bool, workers: int,
) -> None:  # fmt: skip
    """Run ``item``'s ``ot.Benchmark`` on one thread and write its whole log to ``log``.

    ``model`` is the loaded :attr:`BenchmarkSettings.model`. ``workers`` (the problems
    running at a time) is recorded as an experiment parameter, beside ``host``, this
    machine's name.
    """
    with one_thread():
        _benchmark_problem_now(item, log, robot, model, settings, progress, workers)


def _benchmark_problem_now(item, log, robot, model, settings, progress, workers) -> None:
    from ompl import geometric as og
    from ompl import tools as ot

    # from the package at call time, so a test can stand in for make_planner or make_setup
    from ..planning import MetricPlanner, make_planner, make_setup, path_sv

    problem = item.problem
    ss = make_setup(
        robot,
        problem.scene,
        start=problem.start,
        goal=problem.goal,
        workspace_resolution=settings.workspace_resolution,
    )
    si = ss.getSpaceInformation()
    bench = ot.Benchmark(ss, f"{robot.name}-{item.name}")
    range_spec, step = tree_range(settings.planner_range, si)
    for kind, name, value in _experiment_parameters(item, robot, ss, settings, range_spec):
        bench.addExperimentParameter(name, kind, value)
    bench.addExperimentParameter("workers", "INTEGER", str(int(workers)))
    bench.addExperimentParameter("host", "STRING", socket.gethostname())
    for metric_name in settings.metrics:
        for planner in settings.planners:
            metric = make_metric(metric_name, robot, model, seed=settings.seed)
            options = {"range": step} if planner in TREE_PLANNERS else {}
            bench.addPlanner(make_planner(planner, si, metric, **options))
    for name in settings.references:  # the bindings have no og.LazyPRM
        reference = {"prm": og.PRM, "rrtconnect": og.RRTConnect, "kpiece1": og.KPIECE1}[name](si)
        if name != "prm":
            reference.setRange(step)
        bench.addPlanner(reference)

    hook: dict = {}

    def add_path_sv(planner, run, hook=hook):
        recorded = hook["recorder"].runs.get(planner.getName())
        solution = getattr(planner, "last_solution", None)
        if recorded and solution is not None and not solution[1] and model is not None:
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
    bench.saveResultsToFile(str(log))
    recorder.merge(log)


def _experiment_parameters(item, robot, ss, settings, range_spec) -> list[tuple[str, str, str]]:
    """``(type, name, value)`` of what the problem's experiment records about its settings."""
    return [
        ("STRING", "robot", robot.name),
        ("STRING", "scene", item.scene),
        ("INTEGER", "problem_seed", str(item.seed)),
        ("STRING", "motion_validator", validator_name(ss)),
        ("STRING", "tree_range", range_spec),
        ("STRING", "sv_model", settings.model),
    ]
