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
:mod:`.cluster`), with the same runs and files; the experiment
parameters ``workers`` and ``host`` say how many ran at a time and where.

One module per job:

- :mod:`.settings`: :class:`BenchmarkSettings`, what a benchmark runs;
- :mod:`.problems`: reading and checking the problems, their run seeds;
- :mod:`.task`: one problem's ``ot.Benchmark`` into its log (with
  :class:`~sv_planning.planning.PropertyRecorder`);
- :mod:`.serial` and :mod:`.cluster`: the two runners of the tasks, in this process or on a
  Dask cluster;
- :mod:`.runner`: :func:`run_benchmark`, the folder, resuming and the database;
- :mod:`.analysis` and :mod:`.plots`: what the database says; :mod:`.report`:
  :func:`machine` for the tables' headers.
"""

from ..planning.recorder import PropertyRecorder
from .analysis import read_runs, success_curve, success_curves, summary
from .cluster import ClusterRun, check_workers, run_on_cluster
from .plots import (
    METRIC_STYLES,
    PLANNER_COLOURS,
    REFERENCE_STYLE,
    draw_success,
    line_style,
    plot,
    plot_success,
    pyplot,
)
from .problems import BenchmarkProblem, FailedProblem, SkippedProblem, read_problems, run_seed
from .report import machine
from .runner import BenchmarkRun, run_benchmark
from .serial import run_serially
from .settings import BenchmarkSettings
from .task import benchmark_problem, one_thread

__all__ = [
    "METRIC_STYLES",
    "PLANNER_COLOURS",
    "REFERENCE_STYLE",
    "BenchmarkProblem",
    "BenchmarkRun",
    "BenchmarkSettings",
    "ClusterRun",
    "FailedProblem",
    "PropertyRecorder",
    "SkippedProblem",
    "benchmark_problem",
    "check_workers",
    "draw_success",
    "line_style",
    "machine",
    "one_thread",
    "plot",
    "plot_success",
    "pyplot",
    "read_problems",
    "read_runs",
    "run_benchmark",
    "run_on_cluster",
    "run_seed",
    "run_serially",
    "success_curve",
    "success_curves",
    "summary",
]
