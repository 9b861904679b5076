"""What one benchmark runs: :class:`BenchmarkSettings`, checked when made."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import PlanningError
from ..planning.factories import METRICS, PLANNERS, tree_range
from ..planning.motion import check_workspace_resolution

#: OMPL's C++ planners a benchmark can run beside ours as references.
REFERENCE_PLANNERS = ("prm", "rrtconnect", "kpiece1")
DEFAULT_REFERENCES = ("prm", "rrtconnect")


@dataclass(frozen=True)
class BenchmarkSettings:
    """What one benchmark runs: every planner x metric, ``runs`` times on every problem.

    Recorded in ``OUT/benchmark.json`` (:meth:`record`; a folder made with other settings
    is refused, one made with these is resumed) and sent to the Dask workers with each
    problem. Sequences are kept as tuples, numbers as ``float``/``int``.

    Attributes:
        scenes: generated scene names (each giving ``problems`` problems, seeded ``seed``,
            ``seed + 1``, ...) or MotionBenchMaker-style problem folders.
        planners: our planners, of :data:`~sv_planning.planning.factories.PLANNERS`.
        metrics: the metrics each planner runs with, of
            :data:`~sv_planning.planning.factories.METRICS`.
        time_limit: seconds per run.
        runs: runs of each planner and metric per problem.
        seed: the first generated problem's seed (the problems' run seeds are
            :func:`~sv_planning.benchmarking.run_seed`'s); OMPL's RNG gets ``seed + 1``.
        problems: problems per generated scene.
        references: OMPL's C++ planners to run beside ours, with OMPL's own distance, of
            :data:`REFERENCE_PLANNERS` (``()``: none). The default is PRM and RRT-Connect;
            OMPL.app's rigid-body problems are also benchmarked with ``"kpiece1"``.
        workspace_resolution: metres; checks motions with a
            :class:`~sv_planning.planning.WorkspaceMotionValidator` instead of OMPL's
            discrete validator (None); the experiment parameter ``motion_validator`` says
            which one ran.
        planner_range: RRT's and RRT-Connect's longest step (ours and OMPL's), a C-space
            length or a share of the maximum extent such as ``"10%"``
            (:func:`~sv_planning.planning.factories.tree_range`; None: OMPL's 20 %),
            recorded as the experiment parameter ``tree_range``.
        model: the SV′ network, a pretrained variant of the robot's (``"fast"``,
            ``"fast1"``, ``"default"``) or a checkpoint folder, recorded as ``sv_model``.

    Raises:
        PlanningError: an unknown planner or metric, or a count, time, step or resolution
            that is not positive.
    """

    scenes: tuple[str, ...]
    planners: tuple[str, ...]
    metrics: tuple[str, ...]
    time_limit: float
    runs: int
    seed: int = 0
    problems: int = 1
    references: tuple[str, ...] = DEFAULT_REFERENCES
    workspace_resolution: float | None = None
    planner_range: str | float | None = None
    model: str = "fast"

    def __post_init__(self):
        scenes = _names("scenes", self.scenes)
        planners = _names("planners", self.planners)
        metrics = _names("metrics", self.metrics)
        references = _names("references", self.references)
        for name in references:
            if name not in REFERENCE_PLANNERS:
                raise PlanningError(
                    f"unknown reference planner {name!r}: expected {', '.join(REFERENCE_PLANNERS)}"
                )
        for name in planners:
            if name not in PLANNERS:
                raise PlanningError(f"unknown planner {name!r}: expected {', '.join(PLANNERS)}")
        for name in metrics:
            if name not in METRICS:
                raise PlanningError(f"unknown metric {name!r}: expected {', '.join(METRICS)}")
        if not (_is_count(self.problems) and self.problems >= 1):
            raise PlanningError(f"problems must be >= 1, got {self.problems!r}")
        if not (_is_count(self.runs) and self.runs >= 1):
            raise PlanningError(f"runs must be a positive integer, got {self.runs!r}")
        if not (_is_number(self.time_limit) and self.time_limit > 0):
            raise PlanningError(
                f"the time limit must be a positive number of seconds, got {self.time_limit!r}"
            )
        tree_range(self.planner_range)
        if self.workspace_resolution is not None:
            check_workspace_resolution(self.workspace_resolution)
        normal = dict(
            scenes=scenes, planners=planners, metrics=metrics,
            time_limit=float(self.time_limit), runs=int(self.runs), seed=int(self.seed),
            problems=int(self.problems), references=references, model=str(self.model),
        )  # fmt: skip
        for name, value in normal.items():
            object.__setattr__(self, name, value)  # frozen: set once, here

    def record(self) -> dict:
        """The settings as ``OUT/benchmark.json`` records them (beside the robot).

        The default references and none are recorded as ``"reference": true`` and
        ``false``, as folders were written before other references could be chosen, so
        that those folders resume.
        """
        if self.references in (DEFAULT_REFERENCES, ()):
            references = {"reference": bool(self.references)}
        else:
            references = {"references": list(self.references)}
        return {
            "scenes": list(self.scenes), "planners": list(self.planners),
            "metrics": list(self.metrics), "time_limit": self.time_limit, "runs": self.runs,
            "seed": self.seed, **references, "problems": self.problems,
            "workspace_resolution": self.workspace_resolution,
            "tree_range": self.planner_range, "sv_model": self.model,
        }  # fmt: skip


def _names(field: str, value) -> tuple[str, ...]:
    # a lone string would otherwise pass as the tuple of its letters
    if isinstance(value, str):
        raise PlanningError(f"{field} must be a sequence of names, got the string {value!r}")
    return tuple(str(v) for v in value)


def _is_count(value) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, bool)


def _is_number(value) -> bool:
    return (
        isinstance(value, (int, float, np.integer, np.floating))
        and not isinstance(value, bool)
        and bool(np.isfinite(value))
    )
