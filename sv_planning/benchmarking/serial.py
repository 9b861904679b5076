"""The serial runner: the problems of a benchmark one after another, in this process."""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING

from . import task
from .problems import BenchmarkProblem

if TYPE_CHECKING:
    from .settings import BenchmarkSettings


def run_serially(
    items: list[BenchmarkProblem],
    robot,
    model,
    settings: BenchmarkSettings,
    log_of: Callable[[BenchmarkProblem], Path],
    progress: bool,
) -> Iterator[BenchmarkProblem]:
    """Run each problem of ``items`` here; yield it once its log ``log_of(item)`` is whole.

    Each log is written to ``.log.partial`` and renamed into place, so a problem
    interrupted or failing leaves no log behind. ``model`` is the loaded
    :attr:`~sv_planning.benchmarking.BenchmarkSettings.model`.
    """
    from ompl import util as ou

    # OMPL's C++ planners draw from its RNG; on a cluster, each worker seeds its own
    ou.RNG.setSeed(settings.seed + 1)
    for item in items:
        log = log_of(item)
        partial = log.with_suffix(".log.partial")
        # looked up on the module at call time, so a test can stand in for it
        task.benchmark_problem(item, partial, robot, model, settings, progress, 1)
        os.replace(partial, log)
        yield item
