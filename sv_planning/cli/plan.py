"""``sv-planning plan``: plan one problem with our OMPL planners and a metric."""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import dataclass

import numpy as np

from ..planning.factories import METRICS
from ..robots import available_robots
from ._common import (
    add_allow_changed_robot,
    add_motion_args,
    add_output_args,
    add_robot_args,
    load,
)


def add_parser(sub) -> argparse.ArgumentParser:
    """Add ``plan`` and its options to the subparsers ``sub``."""
    p = sub.add_parser("plan", help="plan one problem with our OMPL planners")
    add_robot_args(
        p, required=False,
        robot_help=f"built-in robot ({', '.join(available_robots())}) or a URDF path "
        "(required unless --problem names the robot)",
    )  # fmt: skip
    where = p.add_mutually_exclusive_group(required=True)
    where.add_argument(
        "--scene",
        help="a MoveIt PlanningScene YAML file, or a built-in scene (arms: table, shelf, "
        "cage, box, bookshelf, box_pick, table_under_pick; lshape: room, window, windows, "
        "narrow)",
    )
    where.add_argument(
        "--problem",
        metavar="FILE.cfg",
        help="an OMPL.app problem (.cfg): its robot and world meshes, start, goal and volume; "
        "its time limit is the default --time, its metric Euclidean distance unless --metric "
        "or --model, its motions checked every 1%% of the volume's diagonal unless "
        "--workspace-resolution or --ompl-validator",
    )
    p.add_argument("--request", help="MoveIt MotionPlanRequest YAML (start and goal)")
    p.add_argument(
        "--planner",
        choices=["prm", "prmcomponents", "lazyprm", "lazyprmheaviest", "rrt", "rrtretry",
                 "rrtconnect", "rrtconnectbackoff"],
        default="rrtconnectbackoff",
        help="the planner (default: rrtconnectbackoff, RRT-Connect backing off from a "
        "colliding step)",
    )  # fmt: skip
    p.add_argument(
        "--metric",
        choices=METRICS,
        default=None,
        help="the distance (default: embedding, the swept-volume embedding: --model's when it "
        "names an embedding checkpoint, else the pretrained models/ROBOT/embed; prefilter, SV′ "
        "of a pairwise --model on the candidates a weighted Euclidean distance keeps, for a "
        "robot without an embedding or a pairwise --model; sv with --paper); "
        "prefilter-embedding: the network ranks the embedding's nearest candidates; se3: "
        "OMPL's SE3StateSpace distance, for a free-flying body",
    )
    p.add_argument(
        "--width",
        type=int,
        help="prefilter candidates per query (64; 30 when the embedding picks them)",
    )
    p.add_argument(
        "--time",
        type=float,
        default=None,
        help="time limit in seconds (5; a --problem's time_limit)",
    )
    p.add_argument(
        "--model",
        help="checkpoint folder (a pairwise network, or an embedding from train --recipe "
        "embed), or a pretrained variant (default, fast, fast1) of a built-in robot: the "
        "network of sv and prefilter, or the embedding, and of the path's reported SV′ "
        "(default: fast1; default with --paper)",
    )
    add_allow_changed_robot(p)
    add_motion_args(p, "RRT and RRT-Connect")
    p.add_argument("--seed", type=int, default=0, help="seed of the scene and the planner")
    p.add_argument(
        "--compare",
        choices=METRICS,
        help="plan the same problem again with this distance (e.g. euclidean), and show both "
        "paths in --html",
    )
    p.add_argument(
        "--html",
        metavar="FILE",
        help="write a 3D page of the scene with the robot animated along the path and the "
        "path's swept volume (opens offline; needs the viz extra: pip install "
        "'sv-planning[viz]')",
    )
    p.add_argument(
        "--save-path",
        metavar="FILE",
        help="write the solution as an OMPL.app .path file (x y z qx qy qz qw a line), "
        "interpolated at the motion validator's resolution; for a rigid body whose "
        "coordinates are (x, y, z, yaw, pitch, roll)",
    )
    add_output_args(p, "only OMPL's errors")
    p.set_defaults(func=run)
    return p


def run(args) -> int:
    """Run ``sv-planning plan`` with the parsed ``args``; returns the exit status."""
    from ompl import util as ou

    from ..planning.factories import make_metric
    from ._common import resolve_configuration

    cfg = _cfg_problem(args)
    resolve_configuration(args)
    _check_time(args.time)
    _check_save_path(args)
    ou.RNG.setSeed(args.seed + 1)  # before any OMPL sampler exists; OMPL refuses 0
    ou.setLogLevel(ou.LOG_ERROR if args.quiet else ou.LOG_WARN)
    if cfg is not None:
        robot = cfg.robot
        problem = _Problem(cfg.problem.scene, cfg.problem.start, cfg.problem.goal)
    else:
        robot = load(args)
        problem = _problem(robot, args)
        _check_rigid_body(robot, args)
    _check_range(args)
    model = _model(robot, args)
    if args.html:
        from ..viz import require_meshcat

        require_meshcat()  # no meshcat: say so before the planning
    # every metric made before the planning: a metric that cannot be made fails first
    names = [args.metric] + ([args.compare] if args.compare else [])
    metrics = [make_metric(n, robot, model, seed=args.seed, width=args.width) for n in names]
    first = _plan(robot, problem, args.metric, metrics[0], model, args)
    result = _result(robot, problem, first, model, args)
    _print_first(robot, problem, first, model, result, args)
    paths = {path_label(args.metric): first.waypoints} if first.solved else {}
    if args.compare:
        other = _plan(robot, problem, args.compare, metrics[1], model, args)
        result["compare"] = _compared(other)
        print(_compare_line(other))
        if other.solved:
            label = path_label(args.compare)
            paths[label if label not in paths else f"{label} (compare)"] = other.waypoints
    if args.save_path:
        result["save_path"], result["save_path_states"] = _save_path(first, args.save_path)
        print(f"path file    {result['save_path']} ({result['save_path_states']} states)")
    if args.html:
        result["html"] = _write_page(robot, problem, paths, args.html)
        print(f"page         {result['html']}")
    if args.json:
        print(json.dumps(result))
    return 0


#: How the page names each metric's path: its own name for every one of
#: :data:`~sv_planning.planning.factories.METRICS`.
LABELS = {
    "sv": "SV′",
    "euclidean": "Euclidean",
    "se3": "SE(3)",
    "prefilter": "SV′ (prefiltered)",
    "embedding": "SV′ (embedding)",
    "prefilter-embedding": "SV′ (prefilter-embedding)",
}


def path_label(metric: str) -> str:
    """The name of ``metric``'s path on the page (:data:`LABELS`; else the metric's name)."""
    return LABELS.get(metric, metric)


@dataclass(frozen=True)
class _Problem:
    scene: object
    start: np.ndarray
    goal: np.ndarray


@dataclass(frozen=True)
class _Planned:
    """One metric's plan of the problem.

    Attributes:
        metric: the metric's name (``--metric`` or ``--compare``).
        planner: our planner, after the solve (its counters, its name).
        setup: the OMPL setup it planned in.
        status: OMPL's planner status.
        seconds: the solve's wall-clock time.
        waypoints: the solution path (the closest approximate one when not solved exactly).
        solved: a path was found; ``exact``: it reaches the goal.
        path_sv: the path's SV′ under the model (None without a model or a path).
    """

    metric: str
    planner: object
    setup: object
    status: object
    seconds: float
    waypoints: np.ndarray
    solved: bool
    exact: bool
    path_sv: float | None


def _check_time(seconds: float) -> None:
    from ..errors import PlanningError

    if not (np.isfinite(seconds) and seconds > 0):
        raise PlanningError(f"--time must be a positive number of seconds, got {seconds:g}")


#: The coordinates of a rigid body that ``--save-path`` writes as an OMPL.app ``.path``.
RIGID_BODY = ("x", "y", "z", "yaw", "pitch", "roll")


def _cfg_problem(args):
    """The ``--problem`` cfg read, and the options it sets by default; None without one.

    Without ``--problem``, ``--robot`` is required and ``--time`` defaults to 5 s. With one,
    ``--robot`` and its options are refused (the cfg names the robot), ``--time`` defaults
    to the cfg's time limit (else 5 s), the metric to Euclidean distance (no network is
    trained for an OMPL.app robot) unless ``--metric`` or ``--model`` is given, and motion
    checking to the problem's workspace resolution (1 % of its volume's diagonal) unless
    ``--workspace-resolution`` or ``--ompl-validator`` is.
    """
    from ..errors import PlanningError
    from ..planning.omplapp import read_cfg

    if args.problem is None:
        if args.robot is None:
            raise PlanningError("plan needs --robot (or --problem FILE.cfg, which names one)")
        if args.time is None:
            args.time = 5.0
        return None
    given = [o for o, v in (("--robot", args.robot), ("--srdf", args.srdf),
                            ("--package-dir", args.package_dirs),
                            ("--lock-joint", args.locked_joints),
                            ("--request", args.request)) if v]  # fmt: skip
    if given:
        raise PlanningError(f"--problem names its robot, start and goal: drop {', '.join(given)}")
    cfg = read_cfg(args.problem)
    if args.time is None:
        args.time = cfg.time_limit if cfg.time_limit is not None else 5.0
    if args.metric is None and args.model is None and not args.paper:
        args.metric = "euclidean"
    if args.workspace_resolution is None and not args.ompl_validator and not args.paper:
        args.workspace_resolution = cfg.workspace_resolution()
    args.robot = cfg.robot.name
    args.scene = str(args.problem)
    return cfg


def _check_rigid_body(robot, args) -> None:
    """``--save-path`` writes the coordinates of a rigid body: refuse any other robot."""
    from ..errors import PlanningError

    if args.save_path and tuple(robot.joint_names) != RIGID_BODY:
        raise PlanningError(
            f"--save-path writes OMPL.app's .path of a rigid body with coordinates "
            f"{', '.join(RIGID_BODY)}; {robot.name} has {', '.join(robot.joint_names)}"
        )


def _check_save_path(args) -> None:
    """A ``--save-path`` whose folder does not exist fails before the planning."""
    from pathlib import Path

    from ..errors import PlanningError

    if args.save_path and not Path(args.save_path).resolve().parent.is_dir():
        raise PlanningError(f"--save-path {args.save_path}: its folder does not exist")


def _save_path(planned: _Planned, path: str) -> tuple[str, int]:
    """Write the solution at the validator's resolution as a ``.path``; (file, states)."""
    from ..errors import PlanningError
    from ..planning.omplapp import write_path

    if not planned.solved:
        raise PlanningError(f"--save-path {path}: no path to write, the planner found none")
    states = planned.setup.interpolated(planned.waypoints)
    return str(write_path(path, planned.setup.robot, states)), int(len(states))


def _problem(robot, args) -> _Problem:
    """The scene, start and goal of ``--scene`` (a file or a built-in) and ``--request``."""
    from pathlib import Path

    from ..errors import PlanningError
    from ..planning import generate_problem, read_request, read_scene

    if Path(args.scene).is_file():
        if not args.request:
            raise PlanningError(f"a scene file ({args.scene}) needs --request for start and goal")
        return _Problem(read_scene(args.scene), *read_request(args.request, robot))
    problem = generate_problem(robot, args.scene, seed=args.seed)
    start, goal = problem.start, problem.goal
    if args.request:
        start, goal = read_request(args.request, robot)
    return _Problem(problem.scene, start, goal)


def _check_range(args) -> None:
    """A bad ``--range``, or one for a planner without a range, fails before the planning."""
    from ..errors import PlanningError
    from ..planning.factories import TREE_PLANNERS, tree_range

    tree_range(args.range)
    if args.range is not None and args.planner not in TREE_PLANNERS:
        raise PlanningError(f"--range is for {', '.join(TREE_PLANNERS)}, not {args.planner}")


def _model(robot, args):
    """The ``--model`` network; None where no metric needs it and the robot ships none.

    Euclidean distance and the embedding need no ``--model``: it then only reports the
    path's SV′, and a robot without the default network plans all the same.
    """
    from ..learn import CheckpointError
    from ..planning.factories import load_model

    metrics = {args.metric, args.compare} - {None}
    if metrics - {"euclidean", "embedding"} or args.model_given:
        return load_model(robot, args.model, args.allow_changed_robot)
    try:
        return load_model(robot, args.model, args.allow_changed_robot)
    except CheckpointError:
        return None


def _plan(robot, problem: _Problem, name: str, metric, model, args) -> _Planned:
    """Plan ``problem`` with the metric ``metric`` (named ``name``) as ``args`` say."""
    from ..planning import path_sv

    planner, ss, status, seconds = _solve(robot, problem, metric, args)
    waypoints = ss.solution()
    solved = bool(ss.haveSolutionPath())
    sv = path_sv(model, waypoints) if (solved and model is not None) else None
    return _Planned(
        name, planner, ss, status, seconds, waypoints, solved, bool(ss.haveExactSolutionPath()),
        sv,
    )  # fmt: skip


def _solve(robot, problem: _Problem, metric, args):
    """Plan the problem with ``metric``: the planner, setup, status and seconds."""
    from ..planning import make_setup, register_metric
    from ..planning.factories import TREE_PLANNERS, tree_range

    ss = make_setup(
        robot,
        problem.scene,
        start=problem.start,
        goal=problem.goal,
        workspace_resolution=args.workspace_resolution,
    )
    options = {"seed": args.seed}
    if args.planner in TREE_PLANNERS:
        options["range"] = tree_range(args.range, ss.getSpaceInformation())[1]
    planner = register_metric(ss, metric, args.planner, **options)
    begin = time.perf_counter()
    status = ss.solve(args.time)
    elapsed = time.perf_counter() - begin
    if planner.last_error is not None:
        raise planner.last_error
    return planner, ss, status, elapsed


def _path_length(planned: _Planned) -> float | None:
    if not planned.solved:
        return None
    return float(np.linalg.norm(np.diff(planned.waypoints, axis=0), axis=1).sum())


def _result(robot, problem: _Problem, planned: _Planned, model, args) -> dict:
    """The ``--json`` object of the plan ``planned``."""
    from ..planning.factories import validator_name

    c = planned.planner.counters
    return {
        "robot": robot.name,
        "scene": problem.scene.name or args.scene,
        "planner": planned.planner.getName(),
        "metric": args.metric,
        "model": args.model if model is not None else None,
        "motion_validator": validator_name(planned.setup),
        "status": planned.status.asString(),
        "solved": planned.solved,
        "exact": planned.exact,
        "time": planned.seconds,
        "path_length": _path_length(planned),
        "path_sv": planned.path_sv,
        "waypoints": int(len(planned.waypoints)),
        "collision_checks": c["collision_checks"],
        "metric_calls": c["metric_calls"],
        "metric_seconds": c["metric_seconds"],
        "local_planner_attempts": c["local_attempts"],
        "local_planner_failures": c["local_failures"],
        "iterations": c["iterations"],
        "graph_states": c["graph_states"],
    }


def _print_first(robot, problem: _Problem, planned: _Planned, model, result, args) -> None:
    """The lines of the ``--metric`` plan: problem, planner, metric, status, path, counters."""
    from ..learn import EmbedModel

    print(
        f"robot        {robot.name} ({robot.dof} DOF), scene {result['scene']} "
        f"({len(problem.scene)} obstacles)"
    )
    print(
        f"planner      {planned.planner.getName()}, time limit {args.time} s, seed {args.seed}, "
        f"motions checked {result['motion_validator']}"
    )
    network = f", network {result['model']}" if result["model"] else ""
    if args.metric == "embedding" and not isinstance(model, EmbedModel):
        network = f" ({robot.name}/embed){network.replace('network', 'path SV′ from')}"
    print(f"metric       {args.metric}{network}")
    print(f"status       {result['status']} in {planned.seconds:.3f} s")
    if planned.solved:
        print(
            f"path         {len(planned.waypoints)} waypoints, length {result['path_length']:.3f}, "
            f"SV' {_sv_text(planned.path_sv)}"
        )
    c = planned.planner.counters
    print(
        f"counters     {c['collision_checks']} collision checks, {c['local_attempts']} local plans "
        f"({c['local_failures']} failed), {c['metric_calls']} metric calls "
        f"({c['metric_seconds'] * 1e3:.1f} ms), {c['graph_states']} states"
    )


def _sv_text(sv: float | None) -> str:
    return f"{sv:.4f} m³" if sv is not None else "n/a (no model)"


def _compared(planned: _Planned) -> dict:
    """The ``--json`` object's ``compare`` entry of the ``--compare`` plan."""
    return {
        "metric": planned.metric,
        "planner": planned.planner.getName(),
        "status": planned.status.asString(),
        "solved": planned.solved,
        "exact": planned.exact,
        "time": planned.seconds,
        "path_sv": planned.path_sv,
        "waypoints": int(len(planned.waypoints)),
    }


def _compare_line(planned: _Planned) -> str:
    line = f"compare      {planned.metric}: {planned.status.asString()} in {planned.seconds:.3f} s"
    if planned.solved:
        line += f", {len(planned.waypoints)} waypoints, SV' {_sv_text(planned.path_sv)}"
    return line


def _write_page(robot, problem: _Problem, paths: dict, path: str) -> str:
    """The ``--html`` page of the paths ``{label: waypoints}``; where it was written."""
    from ..errors import PlanningError
    from ..viz import path_page, save_html

    if not paths:
        raise PlanningError(f"--html {path}: no path to draw, the planner found none")
    return str(save_html(path_page(robot, problem.scene, paths), path))
