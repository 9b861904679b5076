"""What labeling's and benchmarking's ``dask.distributed`` clusters share.

Connecting to a running scheduler (:func:`connect`) or starting a ``LocalCluster`` of
one-thread worker processes (:func:`local_cluster`), the retry policy of their tasks
(:data:`TASK_RETRIES`) and how a task that failed for good is reported
(:func:`failure_reason`), and the versions a worker must share with the client
(:func:`package_versions`). Labeling's tasks are :mod:`sv_planning.learn._dask`'s,
the benchmark's :mod:`sv_planning.benchmarking.cluster`'s; the messages name the job
(``what``) and are raised as the job's error class (``error``).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING

from .errors import SVPlanningError

if TYPE_CHECKING:
    from distributed import Client

#: How often a task that raises is run again (Dask's ``retries``) before it fails for good.
TASK_RETRIES = 2
INSTALL = "pip install 'sv-planning[dask]'"


def import_distributed(what: str = "sv-planning", error: type[SVPlanningError] = SVPlanningError):
    """``dask.distributed``, or ``error`` saying how to install it."""
    try:
        import distributed
    except ImportError as exc:
        raise error(
            f"{what} on a Dask cluster needs dask.distributed ({exc}); install the extra: {INSTALL}"
        ) from exc
    return distributed


@contextmanager
def connect(
    scheduler: str | Client,
    timeout: float,
    what: str = "sv-planning",
    error: type[SVPlanningError] = SVPlanningError,
) -> Iterator[Client]:
    """A client of the cluster ``scheduler``: an address, or a client to use as it is.

    A client made here is closed on exit; one passed in is left open. ``what`` names the
    job in the messages and ``error`` is the class they are raised as.

    Raises:
        SVPlanningError: (``error``) Dask is not installed, ``scheduler`` is neither an
            address nor a client, or no scheduler answers at the address within
            ``timeout`` seconds.
    """
    distributed = import_distributed(what, error)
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


@contextmanager
def local_cluster(
    workers: int, what: str = "sv-planning", error: type[SVPlanningError] = SVPlanningError
) -> Iterator[Client]:
    """A client of a ``LocalCluster`` of ``workers`` worker processes of one thread each.

    Dask's nanny starts each worker with ``OMP_NUM_THREADS``, ``MKL_NUM_THREADS`` and
    ``OPENBLAS_NUM_THREADS`` set to 1 (``distributed.nanny.pre-spawn-environ``). The cluster
    and the client are closed on exit.

    Raises:
        SVPlanningError: (``error``) Dask is not installed.
    """
    import logging
    import warnings

    distributed = import_distributed(what, error)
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


def package_versions() -> dict[str, str]:
    """The sv-planning and OMPL releases installed here: a worker's must be the client's.

    From the installed distributions' metadata; a source tree run without installing it
    reports sv-planning as ``"not installed"``.
    """
    from importlib.metadata import PackageNotFoundError, version

    try:
        ours = version("sv-planning")
    except PackageNotFoundError:
        ours = "not installed"
    return {"sv-planning": ours, "ompl": version("ompl")}
