"""``sv-planning plan``: plan one problem with our OMPL planners and a metric."""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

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
    add_robot_args(p)
    p.add_argument(
        "--scene",
        required=True,
        help="a MoveIt PlanningScene YAML file, or a built-in scene (arms: table, shelf, "
        "cage, box, bookshelf, box_pick, table_under_pick; lshape: room, window, windows, "
        "narrow)",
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
        choices=["sv", "euclidean", "prefilter", "embedding", "prefilter-embedding"],
        default=None,
        help="the distance (default: embedding, the swept-volume embedding: --model's when it "
        "names an embedding checkpoint, else the pretrained models/ROBOT/embed; prefilter, SV′ "
        "of a pairwise --model on the candidates a weighted Euclidean distance keeps, for a "
        "robot without an embedding or a pairwise --model; sv with --paper); "
        "prefilter-embedding: the network ranks the embedding's nearest candidates",
    )
    p.add_argument(
        "--width",
        type=int,
        help="prefilter candidates per query (64; 30 when the embedding picks them)",
    )
    p.add_argument("--time", type=float, default=5.0, help="time limit in seconds (5)")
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
        choices=["sv", "euclidean", "prefilter", "embedding", "prefilter-embedding"],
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
    add_output_args(p, "only OMPL's errors")
    p.set_defaults(func=run)
    return p


def run(args) -> int:
    """Run ``sv-planning plan`` with the parsed ``args``; returns the exit status."""
    from pathlib import Path

    from ompl import util as ou

    from ..errors import PlanningError
    from ..learn.checkpoint import CheckpointError
    from ..planning import generate_problem, path_sv, read_request, read_scene
    from ._common import resolve_configuration

    resolve_configuration(args)
    if not (np.isfinite(args.time) and args.time > 0):
        raise PlanningError(f"--time must be a positive number of seconds, got {args.time:g}")
    ou.RNG.setSeed(args.seed + 1)  # before any OMPL sampler exists; OMPL refuses 0
    ou.setLogLevel(ou.LOG_ERROR if args.quiet else ou.LOG_WARN)
    robot = load(args)
    if Path(args.scene).is_file():
        if not args.request:
            raise PlanningError(f"a scene file ({args.scene}) needs --request for start and goal")
        scene = read_scene(args.scene)
        start, goal = read_request(args.request, robot)
    else:
        problem = generate_problem(robot, args.scene, seed=args.seed)
        scene, start, goal = problem.scene, problem.start, problem.goal
        if args.request:
            start, goal = read_request(args.request, robot)

    from ..benchmarking import TREE_PLANNERS, load_model, tree_range, validator_name

    tree_range(args.range)  # a bad range fails before the planning starts
    if args.range is not None and args.planner not in TREE_PLANNERS:
        raise PlanningError(f"--range is for {', '.join(TREE_PLANNERS)}, not {args.planner}")
    allow = args.allow_changed_robot
    metrics = {args.metric, args.compare} - {None}
    if metrics - {"euclidean", "embedding"} or args.model_given:
        model = load_model(robot, args.model, allow)
    else:
        try:  # only to report the path's SV
            model = load_model(robot, args.model, allow)
        except CheckpointError:
            model = None
    from ..benchmarking import make_metric

    if args.html:
        from ..viz import require_meshcat

        require_meshcat()  # no meshcat: say so before the planning

    metric = make_metric(args.metric, robot, model, seed=args.seed, width=args.width)
    other = None  # made before the planning: a metric that cannot be made fails first
    if args.compare:
        other = make_metric(args.compare, robot, model, seed=args.seed, width=args.width)
    planner, ss, status, elapsed = _solve(robot, scene, start, goal, metric, args)
    waypoints = ss.solution()
    solved = bool(ss.haveSolutionPath())
    exact = bool(ss.haveExactSolutionPath())
    length = float(np.linalg.norm(np.diff(waypoints, axis=0), axis=1).sum()) if solved else None
    sv = path_sv(model, waypoints) if (solved and model is not None) else None
    c = planner.counters
    result = {
        "robot": robot.name,
        "scene": scene.name or args.scene,
        "planner": planner.getName(),
        "metric": args.metric,
        "model": args.model if model is not None else None,
        "motion_validator": validator_name(ss),
        "status": status.asString(),
        "solved": solved,
        "exact": exact,
        "time": elapsed,
        "path_length": length,
        "path_sv": sv,
        "waypoints": int(len(waypoints)),
        "collision_checks": c["collision_checks"],
        "metric_calls": c["metric_calls"],
        "metric_seconds": c["metric_seconds"],
        "local_planner_attempts": c["local_attempts"],
        "local_planner_failures": c["local_failures"],
        "iterations": c["iterations"],
        "graph_states": c["graph_states"],
    }
    print(
        f"robot        {robot.name} ({robot.dof} DOF), scene {result['scene']} "
        f"({len(scene)} obstacles)"
    )
    print(
        f"planner      {planner.getName()}, time limit {args.time} s, seed {args.seed}, "
        f"motions checked {result['motion_validator']}"
    )
    network = f", network {result['model']}" if result["model"] else ""
    from ..learn.embed_model import EmbedModel

    if args.metric == "embedding" and not isinstance(model, EmbedModel):
        network = f" ({robot.name}/embed){network.replace('network', 'path SV′ from')}"
    print(f"metric       {args.metric}{network}")
    print(f"status       {result['status']} in {elapsed:.3f} s")
    if solved:
        sv_text = f"{sv:.4f} m³" if sv is not None else "n/a (no model)"
        print(f"path         {len(waypoints)} waypoints, length {length:.3f}, SV' {sv_text}")
    print(
        f"counters     {c['collision_checks']} collision checks, {c['local_attempts']} local plans "
        f"({c['local_failures']} failed), {c['metric_calls']} metric calls "
        f"({c['metric_seconds'] * 1e3:.1f} ms), {c['graph_states']} states"
    )
    paths = {_LABELS.get(args.metric, args.metric): waypoints} if solved else {}
    if other is not None:
        planner2, ss2, status2, elapsed2 = _solve(robot, scene, start, goal, other, args)
        path2 = ss2.solution()
        solved2 = bool(ss2.haveSolutionPath())
        sv2 = path_sv(model, path2) if (solved2 and model is not None) else None
        result["compare"] = {
            "metric": args.compare,
            "planner": planner2.getName(),
            "status": status2.asString(),
            "solved": solved2,
            "exact": bool(ss2.haveExactSolutionPath()),
            "time": elapsed2,
            "path_sv": sv2,
            "waypoints": int(len(path2)),
        }
        line = f"compare      {args.compare}: {status2.asString()} in {elapsed2:.3f} s"
        if solved2:
            sv_text = f"{sv2:.4f} m³" if sv2 is not None else "n/a (no model)"
            line += f", {len(path2)} waypoints, SV' {sv_text}"
            label = _LABELS.get(args.compare, args.compare)
            paths[label if label not in paths else f"{label} (compare)"] = path2
        print(line)
    if args.html:
        from ..viz import path_page, save_html

        if not paths:
            raise PlanningError(f"--html {args.html}: no path to draw, the planner found none")
        result["html"] = str(save_html(path_page(robot, scene, paths), args.html))
        print(f"page         {result['html']}")
    if args.json:
        print(json.dumps(result))
    return 0


#: How the page names each metric's path.
_LABELS = {"sv": "SV′", "prefilter": "SV′ (prefiltered)", "euclidean": "Euclidean"}


def _solve(robot, scene, start, goal, metric, args):
    """Plan the problem with ``metric``: the planner, setup, status and seconds."""
    from ..benchmarking import TREE_PLANNERS, tree_range
    from ..planning import make_setup, register_metric

    ss = make_setup(
        robot, scene, start=start, goal=goal, workspace_resolution=args.workspace_resolution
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
