"""Labeling on a ``dask.distributed`` cluster: one task per shard, its rows sent back.

A task labels one shard on a worker and *returns* its arrays; the process that called
:func:`~sv_planning.learn.dataset.build_dataset` writes the shard atomically and records it
in the manifest, exactly as with local processes. So the workers need no shared
filesystem, and a worker that dies in the middle of a shard leaves nothing behind: the
scheduler runs the task again on another worker, and since a shard is a pure function of
(spec, index), the retry gives the same rows.

Failures and retries: a task that raises is retried ``TASK_RETRIES`` times (Dask's
``retries``); a task whose worker dies is rescheduled by the scheduler up to its
``distributed.scheduler.allowed-failures`` times (3 by default), then fails with
``KilledWorker``. Either way a shard that fails for good stops the run with a
:class:`~sv_planning.learn.dataset.DatasetError`; the shards written until then stay in
the manifest and the same command resumes from them.

At most ``IN_FLIGHT_PER_THREAD`` tasks per worker thread are submitted at a time (checked
again every few seconds, so workers that join later are used), which keeps both this
process's and the cluster's memory flat however many shards the dataset has.

:func:`connect`, :func:`local_cluster` and :func:`failure_reason` serve the planning
benchmark's tasks too (:mod:`sv_planning._benchmark_dask`).
"""

from __future__ import annotations

import itertools
import time
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING

from ..errors import SVPlanningError
from ..sweep import LABELER_VERSION
from . import dataset as _dataset
from .dataset import DatasetError, DatasetSpec

if TYPE_CHECKING:
    from distributed import Client

TASK_RETRIES = 2
IN_FLIGHT_PER_THREAD = 2
_RECOUNT_S = 5.0
_INSTALL = "pip install 'sv-planning[dask]'"


@contextmanager
def connect(
    scheduler: str | Client,
    timeout: float,
    what: str = "labeling",
    error: type[SVPlanningError] = DatasetError,
) -> Iterator[Client]:
    """A client of the cluster ``scheduler``: an address, or a client to use as it is.

    A client made here is closed on exit; one passed in is left open. ``what`` names the
    job in the messages and ``error`` is the class they are raised as.

    Raises:
        DatasetError: (or ``error``) Dask is not installed, ``scheduler`` is neither an
            address nor a client, or no scheduler answers at the address within
            ``timeout`` seconds.
    """
    distributed = _import_distributed(what, error)
    if isinstance(scheduler, distributed.Client):
        yield scheduler
        return
    if not isinstance(scheduler, str):
        raise error(
            "scheduler must be an address such as 'tcp://10.0.0.5:8786' or a "
            f"distributed.Client, got {scheduler!r}"
        )
    failure = None
    try:
        client = distributed.Client(scheduler, timeout=timeout, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        failure = f"{type(exc).__name__}: {exc}"
    if failure is not None:
        # raised outside the except block: a chained exception would keep the half-made
        # client alive, whose close at exit then hangs for seconds
        raise error(
            f"cannot reach a Dask scheduler at {scheduler!r} within {timeout:g} s ({failure}); "
            "start one with `dask scheduler` and pass the address it prints"
        )
    try:
        yield client
    finally:
        client.close()


def _import_distributed(what: str = "labeling", error: type[SVPlanningError] = DatasetError):
    """``dask.distributed``, or ``error`` saying how to install it."""
    try:
        import distributed
    except ImportError as exc:
        raise error(
            f"{what} on a Dask cluster needs dask.distributed ({exc}); install the extra: "
            f"{_INSTALL}"
        ) from exc
    return distributed


@contextmanager
def local_cluster(
    workers: int, what: str = "labeling", error: type[SVPlanningError] = DatasetError
) -> Iterator[Client]:
    """A client of a ``LocalCluster`` of ``workers`` worker processes of one thread each.

    Dask's nanny starts each worker with ``OMP_NUM_THREADS``, ``MKL_NUM_THREADS`` and
    ``OPENBLAS_NUM_THREADS`` set to 1 (``distributed.nanny.pre-spawn-environ``). The cluster
    and the client are closed on exit.

    Raises:
        DatasetError: (or ``error``) Dask is not installed.
    """
    import logging
    import warnings

    distributed = _import_distributed(what, error)
    with warnings.catch_warnings():
        # the scheduler's HTTP server (metrics, health) takes a free port when 8787 is taken
        warnings.filterwarnings("ignore", "Port .* is already in use")
        cluster = distributed.LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.ERROR,
        )
    with (
        cluster,
        distributed.Client(cluster, set_as_default=False) as client,
    ):
        client.wait_for_workers(workers)
        yield client


def failure_reason(exc: BaseException, retries: int = TASK_RETRIES) -> str:
    """Why a Dask task failed for good: its worker kept dying, or it kept raising ``exc``."""
    from distributed import KilledWorker

    if isinstance(exc, KilledWorker):
        return (
            "its worker died on every attempt (the scheduler's "
            "distributed.scheduler.allowed-failures)"
        )
    why = f"it raised {type(exc).__name__}: {exc} on all {retries + 1} attempts"
    if isinstance(exc, ImportError):
        why += " (is the same sv-planning installed on every worker?)"
    return why


def _label_task(spec: DatasetSpec, k: int, labeler_version: str) -> dict:
    """On a worker: the arrays of shard ``k``, from this worker thread's cached labeler."""
    if labeler_version != LABELER_VERSION:
        raise DatasetError(
            f"this worker's sv-planning has labeler version {LABELER_VERSION!r}, the client's "
            f"{labeler_version!r}: install the same sv-planning on the client and every worker"
        )
    # looked up on the module at call time, so a test can stand in for label_shard
    return _dataset.label_shard(spec, k, _dataset._labeler_for(spec))


def _in_flight_limit(client: Client) -> int:
    return max(2, IN_FLIGHT_PER_THREAD * sum(client.nthreads().values()))


def label_on_cluster(
    client: Client, spec: DatasetSpec, todo: list[int]
) -> Iterator[tuple[int, dict]]:
    """Yield ``(k, arrays)`` for the shards ``todo`` as the cluster finishes them.

    Closing the generator early cancels the tasks not yet finished.

    Raises:
        DatasetError: a shard failed on every attempt.
    """
    from distributed import as_completed

    # keys new to each run: a task cancelled by an earlier run on the same client may still
    # be cancelling on the scheduler, and would cancel a new task of the same key with it
    run = uuid.uuid4().hex
    pending = iter(todo)
    shard_of = {}  # future -> shard index, for the tasks in flight
    running = as_completed(with_results=True, raise_errors=False, loop=client.loop)

    def submit(n: int) -> None:
        for k in itertools.islice(pending, max(n, 0)):
            future = client.submit(
                _label_task,
                spec,
                k,
                LABELER_VERSION,
                key=f"label_shard-{k:05d}-{run}",
                retries=TASK_RETRIES,
            )
            shard_of[future] = k
            running.add(future)

    limit = _in_flight_limit(client)
    counted = time.monotonic()
    submit(limit)
    try:
        for future, result in running:
            k = shard_of.pop(future)
            if future.status == "error":
                exc = future.exception()
                raise DatasetError(_failure_message(k, exc)) from exc
            if future.status != "finished":  # cancelled: the scheduler is gone, or restarted
                raise DatasetError(
                    f"shard {k} ({_dataset.shard_name(k)}) was {future.status} on the Dask "
                    "cluster: is the scheduler still running? The shards completed so far are "
                    "kept, and the same command resumes from them"
                )
            future.release()
            yield k, result
            del result
            if time.monotonic() - counted > _RECOUNT_S:
                limit, counted = _in_flight_limit(client), time.monotonic()
            submit(limit - len(shard_of))
    finally:
        if shard_of:
            client.cancel(list(shard_of))


def _failure_message(k: int, exc: BaseException) -> str:
    why = failure_reason(exc)
    return (
        f"shard {k} ({_dataset.shard_name(k)}) failed on the Dask cluster: {why}; the shards "
        "completed so far are kept, and the same command resumes from them"
    )
