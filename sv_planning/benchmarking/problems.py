"""The problems of a benchmark: read and checked before anything is planned, and their seeds."""

from __future__ import annotations

import warnings
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._warn import warn
from ..errors import SceneError, SVPlanningError
from ..planning.collision import CollisionChecker
from ..planning.generators import available_scenes, generate_problem
from ..planning.moveit import read_request, read_scene
from ..planning.scene import PlanningProblem
from ..robots.robot import BoundsWarning


def run_seed(problem: str, run: int) -> int:
    """The sampler seed of run ``run`` of every one of our planners on ``problem``.

    ``problem`` names it stably: ``SCENE-SEED`` for a generated problem (however many
    problems the benchmark asks for), the file stem for a MotionBenchMaker or an OMPL.app
    one.
    """
    key = zlib.crc32(problem.encode())
    return int(np.random.SeedSequence([key, int(run)]).generate_state(1)[0])


@dataclass(frozen=True)
class BenchmarkProblem:
    """One problem of a benchmark, read and checked before anything is planned.

    Attributes:
        scene: the scene's name (a generated scene, the MotionBenchMaker folder's, or the
            OMPL.app cfg's ``name``).
        name: the problem's name in the log file and the database's experiments.
        seed: the generated problem's seed (the benchmark's seed for a file).
        key: its stable name for :func:`run_seed`.
        problem: the scene, start and goal.
        source: where it came from: ``SCENE seed S``, the scene file's or the cfg's path.
        time_limit: an OMPL.app cfg's ``[benchmark] time_limit`` (None otherwise).
    """

    scene: str
    name: str
    seed: int
    key: str
    problem: object
    source: str
    time_limit: float | None = None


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


def read_problems(
    robot, scenes: list[str], seed: int = 0, problems: int = 1
) -> tuple[list[BenchmarkProblem], list[SkippedProblem]]:
    """Read and check every problem of ``scenes``; nothing is planned.

    An entry of ``scenes`` is a generated scene's name (``problems`` problems, seeds from
    ``seed`` on), a folder laid out as MotionBenchMaker does: ``sceneNNNN.yaml`` (MoveIt
    PlanningScene) beside ``requestNNNN.yaml`` (MotionPlanRequest), one problem per pair,
    or an OMPL.app problem file ``NAME.cfg`` (:func:`~sv_planning.planning.omplapp.read_cfg`:
    its world mesh, start and goal; its robot must be ``robot``, the same mesh and volume).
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
    good: list[BenchmarkProblem] = []
    bad: list[SkippedProblem] = []

    def check(problem):
        checker = CollisionChecker(robot, problem.scene)
        for what, q in (("start", problem.start), ("goal", problem.goal)):
            if not checker.is_valid(q):
                raise SceneError(f"the {what} is in collision")

    for entry in scenes:
        folder = Path(entry)
        if folder.suffix == ".cfg" and not folder.is_dir():
            try:
                item = _cfg_problem(robot, folder, seed)
                check(item.problem)
            except SVPlanningError as exc:
                bad.append(SkippedProblem(str(folder), str(exc)))
                continue
            good.append(item)
            continue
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


def same_robot(a, b) -> bool:
    """Whether robots ``a`` and ``b`` are the same.

    Equal content hashes; for robots built by hand, the same name, joints and bounds.
    """
    if a.spec is not None and b.spec is not None:
        return a.spec == b.spec
    return (
        a.name == b.name
        and tuple(a.joint_names) == tuple(b.joint_names)
        and np.array_equal(a.lower, b.lower)
        and np.array_equal(a.upper, b.upper)
    )


def _cfg_problem(robot, path: Path, seed: int) -> BenchmarkProblem:
    """The OMPL.app problem ``path`` for ``robot`` (its robot must be ``robot``)."""
    from ..planning.omplapp import read_cfg

    cfg = read_cfg(path)
    if not same_robot(cfg.robot, robot):
        raise SceneError(
            f"its robot ({cfg.robot_file.name}, positions in the volume {cfg.volume[0].tolist()} "
            f"to {cfg.volume[1].tolist()}) is not the benchmark's {robot.name}"
        )
    problem = PlanningProblem(cfg.problem.scene, cfg.problem.start, cfg.problem.goal, robot.name)
    return BenchmarkProblem(cfg.name, path.stem, seed, path.stem, problem, str(path),
                            cfg.time_limit)  # fmt: skip
