"""Benchmarks on a ``dask.distributed`` cluster: one task per problem, its log sent back.

A task runs one problem's ``ompl.tools.Benchmark`` on a worker, exactly as the serial
runner runs it (:func:`.task.benchmark_problem`: the same planners, the same
:func:`~sv_planning.benchmarking.run_seed` samples, one thread), into a temporary file on
the worker, and *returns* the log's text; the process that called
:func:`~sv_planning.benchmarking.run_benchmark` writes the log (``.partial`` and rename)
and the database. So the workers need no shared filesystem, and a worker that dies in the
middle of a problem leaves nothing behind: the scheduler runs the task again on another
worker, whose log is the only one written, so no run is counted twice.

Failures and retries are labeling's (:mod:`sv_planning._dask`): a task that raises
is retried ``TASK_RETRIES`` times, a task whose worker dies is rescheduled up to the
scheduler's ``distributed.scheduler.allowed-failures`` times; a problem that fails for good
is reported with its reason while the other problems finish.

Honest time limits: a worker process runs one problem at a time whatever its thread count
(a lock), on one thread (:func:`.task.one_thread`), and the client
warns when a host has more worker processes than cores. Every problem is submitted at once:
problems are few (hundreds) and small, and the scheduler queues them.
"""

from __future__ import annotations

import os
import tempfile
import threading
import uuid
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING

from .._dask import TASK_RETRIES, failure_reason, package_versions
from .._warn import warn
from ..errors import PlanningError
from . import task
from .problems import BenchmarkProblem

if TYPE_CHECKING:
    from distributed import Client

    from ..robots import Robot, RobotSpec
    from .settings import BenchmarkSettings

#: Seconds to wait for a cluster with no workers to get its first.
WORKER_WAIT_S = 30.0

_ONE_AT_A_TIME = threading.Lock()
_LOADED: dict = {}
_SEEDED: list[int] = []


def _cores() -> int:
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _loaded(spec: RobotSpec, settings, allow_changed_robot: bool):
    """This worker's robot and SV′ network, made once and reused while they are the same."""
    from ..robots import load_robot

    key = (spec, settings.model, settings.metrics, allow_changed_robot)
    if _LOADED.get("key") != key:
        _LOADED.clear()
        robot = load_robot(spec)  # refuses files whose content hash differs from the client's
        model = task.network(robot, settings, allow_changed_robot)
        _LOADED.update(key=key, robot=robot, model=model)
    return _LOADED["robot"], _LOADED["model"]


def _problem_task(
    spec: RobotSpec,
    settings: BenchmarkSettings,
    allow_changed_robot: bool,
    item: BenchmarkProblem,
    workers: int,
    versions: dict[str, str],
) -> str:
    """On a worker: the whole ``.log`` text of ``item``'s benchmark."""
    from ompl import util as ou

    here = package_versions()  # what must match for the runs to be alike
    if versions != here:
        raise PlanningError(
            f"this worker runs {here}, the client {versions}: install the same sv-planning "
            "and OMPL on the client and every worker"
        )
    with _ONE_AT_A_TIME:  # a worker of several threads still runs one problem at a time
        robot, model = _loaded(spec, settings, allow_changed_robot)
        ou.setLogLevel(ou.LOG_ERROR)
        if not _SEEDED:  # OMPL's RNG takes a seed only before its first use in a process
            ou.RNG.setSeed(settings.seed + 1)
            _SEEDED.append(settings.seed + 1)
        with tempfile.TemporaryDirectory(prefix="sv-planning-benchmark-") as tmp:
            partial = Path(tmp) / "problem.log"
            # looked up on the module at call time, so a test can stand in for it
            task.benchmark_problem(item, partial, robot, model, settings, False, workers)
            return partial.read_text()


def _host(address: str) -> str:
    return address.split("://", 1)[-1].rsplit(":", 1)[0]


def check_workers(client: Client) -> int:
    """The cluster's worker processes, after warning about workers that share cores.

    Raises:
        PlanningError: the cluster has had no worker for :data:`WORKER_WAIT_S` seconds.
    """
    try:
        client.wait_for_workers(1, timeout=WORKER_WAIT_S)
    except TimeoutError:
        raise PlanningError(
            f"the Dask cluster at {client.scheduler.address} has no workers after "
            f"{WORKER_WAIT_S:g} s; start them with `dask worker ADDRESS --nthreads 1`, one "
            "per core"
        ) from None
    threads = client.nthreads()
    cores = client.run(_cores, on_error="ignore")
    hosts: dict[str, list[str]] = {}
    for address in threads:
        hosts.setdefault(_host(address), []).append(address)
    for host, addresses in sorted(hosts.items()):
        have = max((cores[a] for a in addresses if a in cores), default=None)
        if have is not None and len(addresses) > have:
            warn(
                f"{len(addresses)} Dask workers share the {have} cores of {host}: time-limited "
                "runs that share a core solve less; use at most one worker per core",
                RuntimeWarning,
            )
    several = sorted(a for a, n in threads.items() if n > 1)
    if several:
        warn(
            f"Dask workers {', '.join(several)} have several threads; each runs one problem "
            "at a time on one thread, so the others idle: start workers with --nthreads 1",
            RuntimeWarning,
        )
    return len(threads)


class ClusterRun:
    """The problems ``items`` of one benchmark, run as tasks on ``client``'s cluster.

    Attributes:
        workers: the cluster's worker processes when the problems were submitted, recorded
            as each experiment's ``workers``.
    """

    def __init__(
        self,
        client: Client,
        robot: Robot,
        settings: BenchmarkSettings,
        allow_changed_robot: bool,
        items: list[BenchmarkProblem],
        progress: bool,
    ):
        self.client, self.robot, self.settings = client, robot, settings
        self.allow_changed_robot, self.items, self.progress = allow_changed_robot, items, progress
        self.workers = check_workers(client) if items else len(client.nthreads())

    def results(self) -> Iterator[tuple[BenchmarkProblem, str | None, str | None]]:
        """Yield ``(problem, log text, None)`` as the cluster finishes each problem.

        A problem that failed for good gives ``(problem, None, reason)``. Closing the
        generator early cancels the problems not yet finished.

        Raises:
            PlanningError: a task was cancelled (the scheduler went away or restarted).
        """
        from distributed import as_completed
        from tqdm import tqdm

        client = self.client
        # keys new to each run: a task cancelled by an earlier run on the same client may
        # still be cancelling on the scheduler, and would cancel a new one of the same key
        run = uuid.uuid4().hex
        versions = package_versions()
        problem_of = {}
        for k, item in enumerate(self.items):
            future = client.submit(
                _problem_task, self.robot.spec, self.settings, self.allow_changed_robot, item,
                self.workers, versions, key=f"benchmark-{k:05d}-{item.name}-{run}",
                retries=TASK_RETRIES,
            )  # fmt: skip
            problem_of[future] = item
        bar = tqdm(
            total=len(self.items),
            unit="problem",
            desc=f"benchmark {self.robot.name} on {self.workers} Dask worker(s)",
            disable=not self.progress,
        )
        try:
            for future in as_completed(list(problem_of), loop=client.loop):
                item = problem_of.pop(future)
                if future.status == "finished":
                    text = future.result()
                    future.release()
                    yield item, text, None
                elif future.status == "error":
                    yield item, None, failure_reason(future.exception())
                else:
                    raise PlanningError(
                        f"problem {item.name} ({item.source}) was {future.status} on the Dask "
                        "cluster: is the scheduler still running? The logs finished so far "
                        "are kept, and the same command resumes from them"
                    )
                bar.update()
        finally:
            bar.close()
            if problem_of:
                client.cancel(list(problem_of))


def run_on_cluster(client, robot, settings, allow_changed_robot, items, progress) -> ClusterRun:
    """The problems ``items`` as tasks on ``client``'s cluster (see :class:`ClusterRun`)."""
    return ClusterRun(client, robot, settings, allow_changed_robot, items, progress)
