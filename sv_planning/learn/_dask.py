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

This module does not import :mod:`~sv_planning.learn.dataset` (which calls it):
:func:`~sv_planning.learn.dataset.build_dataset` hands :func:`label_on_cluster` the task a
worker runs (:func:`~sv_planning.learn.dataset.label_task`), the shards' file names and
its error class. Connecting to the cluster and the retry policy are shared with the
planning benchmark's tasks (:mod:`sv_planning._dask`).
"""

from __future__ import annotations

import itertools
import time
import uuid
from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING

from .._dask import TASK_RETRIES, failure_reason
from ..errors import SVPlanningError
from ..sweep import LABELER_VERSION

if TYPE_CHECKING:
    from distributed import Client

IN_FLIGHT_PER_THREAD = 2
_RECOUNT_S = 5.0


def _in_flight_limit(client: Client) -> int:
    return max(2, IN_FLIGHT_PER_THREAD * sum(client.nthreads().values()))


def label_on_cluster(
    client: Client,
    spec,
    todo: list[int],
    task: Callable[..., dict],
    shard_name: Callable[[int], str],
    error: type[SVPlanningError],
) -> Iterator[tuple[int, dict]]:
    """Yield ``(k, arrays)`` for the shards ``todo`` of ``spec`` as the cluster finishes them.

    A worker runs ``task(spec, k, labeler_version)`` for shard ``k`` (a module-level function,
    which Dask sends by name); ``shard_name(k)`` names the shard in the messages. Closing the
    generator early cancels the tasks not yet finished.

    Raises:
        SVPlanningError: (``error``) a shard failed on every attempt, or was cancelled.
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
                task,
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
                raise error(_failure_message(k, shard_name(k), exc)) from exc
            if future.status != "finished":  # cancelled: the scheduler is gone, or restarted
                raise error(
                    f"shard {k} ({shard_name(k)}) was {future.status} on the Dask "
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


def _failure_message(k: int, name: str, exc: BaseException) -> str:
    why = failure_reason(exc)
    return (
        f"shard {k} ({name}) failed on the Dask cluster: {why}; the shards "
        "completed so far are kept, and the same command resumes from them"
    )
