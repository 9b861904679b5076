"""The ``sv-planning`` command.

Subcommands:
    sweep   the swept volume of one motion: ``sv-planning sweep --robot lshape --q1 ... --q2 ...``
    label   a dataset of labeled motions (shards + manifest), resumable
    train   fit an SVNet to a dataset and save a checkpoint
    evaluate  score a checkpoint on held-out datasets, draw Figures 3 and 4
    plan    plan one problem with our planners and a metric
    demo    the main job: labels against the network, then planning with SV′ and Euclidean
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from .errors import SVPlanningError
from .robots import available_robots, load_robot
from .sweep import SweptVolumeLabeler


def _add_label_settings(p: argparse.ArgumentParser) -> None:
    p.add_argument("--resolution", type=float, default=0.025, help="cube side Δ in metres (0.025)")
    p.add_argument("--steps", type=int, default=100, help="interpolation steps N (100)")


def _robot_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--robot",
        required=True,
        help=f"built-in robot ({', '.join(available_robots())}) or a URDF path",
    )
    p.add_argument("--srdf", help="SRDF of a URDF robot")
    p.add_argument("--package-dir", action="append", dest="package_dirs", help="package:// root")


def _load(args) -> object:
    extra = {}
    if args.srdf:
        extra["srdf"] = args.srdf
    if args.package_dirs:
        extra["package_dirs"] = args.package_dirs
    return load_robot(args.robot, **extra)


def _cmd_sweep(args) -> int:
    robot = _load(args)
    labeler = SweptVolumeLabeler(robot, resolution=args.resolution, steps=args.steps)
    start = time.perf_counter()
    stats = labeler.stats(np.array(args.q1, dtype=float), np.array(args.q2, dtype=float))
    elapsed = time.perf_counter() - start
    cells = int(stats.cells[0])
    volume = cells * labeler.cell_volume
    result = {
        "robot": robot.name,
        "q1": list(map(float, args.q1)),
        "q2": list(map(float, args.q2)),
        "resolution": labeler.resolution,
        "steps": labeler.steps,
        "cells": cells,
        "sv": volume,
        "seconds": elapsed,
    }
    print(f"robot       {robot.name} ({robot.dof} DOF)")
    print(f"grid        Δ = {labeler.resolution} m, N = {labeler.steps}")
    print(f"cells       {cells}")
    print(f"swept volume {volume:.6f} m³")
    print(f"time        {elapsed * 1e3:.2f} ms")
    if args.json:
        print(json.dumps(result))
    return 0


def _cmd_demo(args) -> int:
    from pathlib import Path

    from .demo import label_versus_network, planning_comparison, plot, summarize

    rng = np.random.default_rng(args.seed)
    labels = label_versus_network(args.pairs, rng, args.quiet)
    print(
        f"\n1. swept volume of {args.pairs} uniformly random motions per robot: labeler "
        "(Δ = 0.025 m, N = 100) and pretrained network"
    )
    print(f"{'robot':8} {'mean SV m³':>11} {'ms/label':>9} {'SV′ mean rel. error':>20}")
    for r in labels:
        mre = f"{100 * r['mre']:.1f} %" if "mre" in r else "no model"
        print(f"{r['robot']:8} {r['sv_mean']:11.4f} {r['label_s'] * 1e3:9.2f} {mre:>20}")
    runs = planning_comparison(args.seeds, args.time, args.quiet)
    table = summarize(runs)
    print(
        f"\n2. planning, {args.time} s budget per run, {len(runs)} runs (Panda: the shipped "
        "table problem x seeds, generated bookshelf and box_pick; L-shape: generated window)"
    )
    print(
        f"{'robot':7} {'planner':11} {'metric':10} {'solved':>7} {'median s':>9} {'checks':>7} "
        f"{'fail %':>7} {'length':>7} {'path SV′':>9}"
    )
    fmt = lambda v, f: format(v, f) if v is not None else "-"  # noqa: E731
    for r in table:
        fail = 100 * r["local_failure_share"] if r["local_failure_share"] is not None else None
        print(
            f"{r['robot']:7} {r['planner']:11} {r['metric']:10} {r['solved']:3d}/{r['runs']:<3d} "
            f"{fmt(r['median_time'], '9.3f')} {fmt(r['median_checks'], '7.0f')} "
            f"{fmt(fail, '7.1f')} {fmt(r['median_path_length'], '7.2f')} "
            f"{fmt(r['median_path_sv'], '9.3f')}"
        )
    png = plot(runs, Path(args.out) / "demo_planning.png")
    print(f"\nplots: {png}")
    if args.json:
        print(json.dumps({"labels": labels, "planning": table}))
    return 0


def _cmd_label(args) -> int:
    from .learn.dataset import DatasetSpec, build_dataset

    spec = DatasetSpec(
        robot=args.robot,
        pairs=args.pairs,
        seed=args.seed,
        resolution=args.resolution,
        steps=args.steps,
        local_fraction=args.local_fraction,
        local_scale=args.local_scale,
        shard_size=args.shard_size,
        group_size=args.group_size,
    )
    start = time.perf_counter()
    manifest = build_dataset(
        spec, args.out, workers=args.workers, progress=not args.quiet, scheduler=args.scheduler,
        device=args.device,
    )  # fmt: skip
    elapsed = time.perf_counter() - start
    print(
        f"{args.out}: {manifest['rows']} rows in {len(manifest['shards'])} shards "
        f"({elapsed:.1f} s this run)"
    )
    if args.json:
        print(
            json.dumps(
                {
                    "out": str(args.out),
                    "rows": manifest["rows"],
                    "shards": len(manifest["shards"]),
                    "seconds": elapsed,
                }
            )
        )
    return 0


def _cmd_train(args) -> int:
    from dataclasses import replace

    from .learn.checkpoint import save_checkpoint
    from .learn.dataset import load_dataset
    from .learn.train import RECIPES, train

    ds = load_dataset(args.data)
    config = RECIPES[args.recipe]
    changes = {"seed": args.seed}
    if args.hidden:
        changes["hidden"] = tuple(int(h) for h in args.hidden.split(","))
    if args.epochs:
        changes["epochs"] = args.epochs
    if args.rows:
        ds_rows = slice(0, args.rows)
    else:
        ds_rows = slice(None)
    if args.features:
        changes["features"] = args.features
    ranking = None
    if args.rank_data:
        from .learn.train import RankingSet

        rank_ds = load_dataset(args.rank_data)
        if rank_ds.manifest["robot"]["name"] != ds.manifest["robot"]["name"]:
            raise SVPlanningError(
                f"the ranking set {args.rank_data} is for {rank_ds.manifest['robot']['name']}, "
                f"the training set for {ds.manifest['robot']['name']}"
            )
        ranking = RankingSet.from_dataset(rank_ds)
        changes["rank_weight"] = args.rank_weight
    elif args.rank_weight:
        raise SVPlanningError("--rank-weight needs --rank-data (groups of short motions)")
    config = replace(config, **changes)
    robot = ds.manifest["robot"]
    described = load_robot(robot["ref"])
    # the state after every epoch: the same command, rerun after an interruption, resumes
    from pathlib import Path

    state_dir = Path(args.out) / "train-state"
    quiet = args.quiet

    def log(record):
        if not quiet and args.log_every and record["epoch"] % args.log_every == 0:
            from tqdm import tqdm

            tqdm.write(
                " ".join(
                    f"{k} {v:.5g}" if isinstance(v, float) else f"{k} {v}"
                    for k, v in record.items()
                )
            )

    result = train(
        ds.q1[ds_rows],
        ds.q2[ds_rows],
        ds.sv[ds_rows],
        np.array(robot["lower"]),
        np.array(robot["upper"]),
        config,
        device=args.device,
        progress=not quiet,
        log=log,
        periodic=described.revolute_coordinates,
        invariant=described.shift_invariant,
        state_dir=state_dir,
        ranking=ranking,
    )
    spec = ds.manifest["spec"]
    path = save_checkpoint(
        args.out,
        result.net,
        robot={k: robot[k] for k in ("name", "dof", "lower", "upper", "joint_names")},
        label={
            "resolution": spec["resolution"],
            "steps": spec["steps"],
            "labeler_version": ds.manifest["labeler_version"],
        },
        dataset={
            "digest": ds.digest,
            "rows": len(ds.sv[ds_rows]),
            "spec": spec,
            **(
                {"ranking": {"digest": rank_ds.digest, "spec": rank_ds.manifest["spec"]}}
                if ranking is not None
                else {}
            ),
        },
        training={
            "recipe": args.recipe,
            "config": config.to_dict(),
            "seconds": result.seconds,
            "best_epoch": result.best_epoch,
            "epochs_run": len(result.history),
            "train_rows": result.train_rows,
            "val_rows": result.val_rows,
            "device": str(args.device or "auto"),
            "history": result.history,
        },
    )
    import shutil

    shutil.rmtree(state_dir, ignore_errors=True)
    last = result.history[result.best_epoch - 1]
    print(
        f"{path}: {result.net.parameter_count()} parameters, best epoch {result.best_epoch} "
        f"of {len(result.history)}, {result.seconds:.0f} s; "
        + " ".join(f"{k} {v:.4g}" for k, v in last.items() if k != "epoch")
    )
    if args.json:
        print(json.dumps({"checkpoint": str(path), "seconds": result.seconds, **last}))
    return 0


def _cmd_evaluate(args) -> int:
    from .learn.checkpoint import CheckpointError, SVModel, save_metrics
    from .learn.dataset import load_dataset
    from .learn.evaluate import evaluate, figures

    model = SVModel.load(args.model)
    datasets = {}
    for item in args.data:
        name, _, path = item.rpartition("=")
        ds = load_dataset(path)
        made_for = ds.manifest["robot"]["name"]
        if made_for != model.robot_name:
            raise CheckpointError(
                f"{path} holds motions of {made_for!r}; the model was made for {model.robot_name!r}"
            )
        datasets[name or path.rstrip("/").split("/")[-1]] = ds
    results = evaluate(model, datasets)
    print(f"{model} on held-out data")
    for name, m in results.items():
        if "recall@10" in m:
            print(
                f"  {name:14} recall@10 {m['recall@10']:.3f} "
                f"(Euclidean {m['recall@10_euclidean']:.3f}) "
                f"over {m['queries']} queries x {m['candidates']} candidates"
            )
        else:
            print(
                f"  {name:14} MAE {m['mae']:.5f} m³  MRE {100 * m['mre']:.2f} %  R² {m['r2']:.4f}"
                f"  Spearman {m['spearman']:.4f} (Euclidean {m['spearman_euclidean']:.4f})"
                f"  n = {m['rows']}"
            )
    if args.figures:
        first = next(iter(datasets.values()))
        for f in figures(model, first, args.figures):
            print(f"  wrote {f}")
    if args.save:
        save_metrics(args.model, results)
        print(f"  metrics saved in {args.model}")
    if args.json:
        print(json.dumps(results))
    return 0


def _cmd_plan(args) -> int:
    from pathlib import Path

    from ompl import util as ou

    from .errors import PlanningError
    from .learn.checkpoint import CheckpointError, load_pretrained
    from .planning import (
        EuclideanDistance,
        PrefilterDistance,
        SVDistance,
        generate_problem,
        make_setup,
        path_sv,
        read_request,
        read_scene,
        register_metric,
    )

    ou.RNG.setSeed(args.seed + 1)  # before any OMPL sampler exists; OMPL refuses 0
    ou.setLogLevel(ou.LOG_ERROR if args.quiet else ou.LOG_WARN)
    robot = _load(args)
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

    from .benchmarking import TREE_PLANNERS, load_model, tree_range, validator_name

    tree_range(args.range)  # a bad range fails before the planning starts
    if args.range is not None and args.planner not in TREE_PLANNERS:
        raise PlanningError(f"--range is for {', '.join(TREE_PLANNERS)}, not {args.planner}")
    model = None
    if args.model:
        model = load_model(robot, args.model)
    elif args.metric != "euclidean":
        model = load_pretrained(robot)
    else:
        try:  # only to report the path's SV
            model = load_pretrained(robot)
        except CheckpointError:
            model = None
    if args.metric == "euclidean":
        metric = EuclideanDistance(robot.dof)
    elif args.metric == "sv":
        metric = SVDistance(model, robot)
    else:
        metric = PrefilterDistance(model, width=args.width, robot=robot, seed=args.seed)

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
    print(f"status       {result['status']} in {elapsed:.3f} s")
    if solved:
        sv_text = f"{sv:.4f} m³" if sv is not None else "n/a (no model)"
        print(f"path         {len(waypoints)} waypoints, length {length:.3f}, SV' {sv_text}")
    print(
        f"counters     {c['collision_checks']} collision checks, {c['local_attempts']} local plans "
        f"({c['local_failures']} failed), {c['metric_calls']} metric calls "
        f"({c['metric_seconds'] * 1e3:.1f} ms), {c['graph_states']} states"
    )
    if args.json:
        print(json.dumps(result))
    return 0


def _cmd_benchmark(args) -> int:
    import platform

    from .benchmarking import machine, plot, plot_success, run_benchmark, summary, tree_range

    run = run_benchmark(
        args.robot, args.scenes, args.planners.split(","), args.metrics.split(","), args.time,
        args.runs, args.out, seed=args.seed, progress=not args.quiet,
        reference=not args.no_reference, problems=args.problems,
        workspace_resolution=args.workspace_resolution, planner_range=args.range,
        model=args.model, skip_invalid=args.skip_invalid,
    )  # fmt: skip
    db = run.database
    rows = summary(db)
    from importlib.metadata import version

    print(
        f"\n{args.robot}: {args.problems} problem(s) per scene from seed {args.seed}, "
        f"{args.runs} runs per planner and problem, {args.time} s each; motions checked "
        + (
            f"every {args.workspace_resolution:g} m of displacement; "
            if args.workspace_resolution
            else "at C-space steps; "
        )
        + f"tree planners' range {tree_range(args.range)[0]}; SV′ network {args.model}; "
        + f"{machine()}, "
        f"Python {platform.python_version()}, OMPL {version('ompl')}"
    )
    print(
        f"{'scene':18} {'planner':22} {'solved':>7} {'time q1/med/q3 s':>22} "
        f"{'checks':>8} {'fail %':>7} {'length':>7} {'path SV′':>9}"
    )

    def fmt(v, f):
        return format(v, f) if v is not None else f"{'-':>{int(f.split('.')[0])}}"

    for r in rows:
        times = (
            f"{r['time_q1']:.3f}/{r['time_median']:.3f}/{r['time_q3']:.3f}"
            if "time_median" in r
            else "-"
        )
        fail = r.get("local_failure_fraction")
        print(
            f"{r['scene']:18} {r['planner']:22} {r['solved']:3d}/{r['runs']:<3d} "
            f"{times:>22} {fmt(r.get('checks_per_solved'), '8.0f')} "
            f"{fmt(100 * fail if fail is not None else None, '7.1f')} "
            f"{fmt(r.get('path_length'), '7.2f')} {fmt(r.get('path_sv'), '9.3f')}"
        )
    if run.resumed:
        print(f"\nresumed: {len(run.resumed)} problem(s) whose log was there were not run again")
    if run.skipped:
        listed = Path(args.out) / "skipped.json"
        print(f"\nskipped: {len(run.skipped)} problem(s) refused (listed in {listed})")
        for item in run.skipped:
            print(f"  {item.source}: {item.reason}")
    png = plot(db, Path(args.out) / f"{args.robot}_time.png")
    curves = plot_success(db, Path(args.out) / f"{args.robot}_success.png")
    print(f"\ndatabase (Planner Arena): {db}\nplots: {png}, {curves}")
    if args.json:
        skipped = [{"problem": k.source, "reason": k.reason} for k in run.skipped]
        print(json.dumps({"database": str(db), "summary": rows, "resumed": run.resumed,
                          "skipped": skipped}))  # fmt: skip
    return 0


def _motion_args(p: argparse.ArgumentParser, tree_planners: str) -> None:
    """``--workspace-resolution`` and ``--range``, shared by ``plan`` and ``benchmark``."""
    p.add_argument(
        "--workspace-resolution",
        type=float,
        default=None,
        metavar="M",
        help="check motions at states no point of the robot moves more than M metres between "
        "(default: OMPL's validator, C-space steps)",
    )
    p.add_argument(
        "--range",
        default=None,
        metavar="R",
        help=f"longest step of {tree_planners}: a C-space length, or N%% of the space's "
        "maximum extent (default 20%%, OMPL's)",
    )


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``sv-planning``."""
    parser = argparse.ArgumentParser(
        prog="sv-planning", description="Swept volume as a distance metric for motion planning."
    )
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("sweep", help="swept volume of one straight C-space motion")
    _robot_arg(p)
    p.add_argument("--q1", type=float, nargs="+", required=True, help="start configuration")
    p.add_argument("--q2", type=float, nargs="+", required=True, help="end configuration")
    _add_label_settings(p)
    p.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    p.set_defaults(func=_cmd_sweep)

    p = sub.add_parser("label", help="label a dataset of random motions (resumable)")
    p.add_argument("--robot", required=True, help="built-in robot name or URDF path")
    p.add_argument("--pairs", type=int, required=True, help="number of motions")
    p.add_argument("--out", required=True, help="dataset folder (created; resumed if present)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--workers", type=int, default=None, help="processes (default: all CPUs)")
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="label on this dask.distributed scheduler (tcp://host:8786) instead of local "
        "processes; needs sv-planning[dask]",
    )
    p.add_argument(
        "--device",
        help="label in this process with the torch backend on this device (cuda, cuda:1, cpu); "
        "the same labels as the default C kernel",
    )
    p.add_argument(
        "--local-fraction", type=float, default=0.0, help="share of short motions (c2 near c1)"
    )
    p.add_argument(
        "--local-scale",
        type=float,
        default=0.1,
        help="short motions move each coordinate by at most this share of its range",
    )
    p.add_argument("--shard-size", type=int, default=1000, help="rows per shard (1000)")
    p.add_argument(
        "--group-size",
        type=int,
        default=1,
        help="rows per shared c1: a query and its candidates (for recall@10)",
    )
    _add_label_settings(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    p.set_defaults(func=_cmd_label)

    p = sub.add_parser("train", help="train an SVNet on a dataset and save a checkpoint")
    p.add_argument("--data", required=True, help="dataset folder (from `sv-planning label`)")
    p.add_argument("--out", required=True, help="checkpoint folder to write")
    p.add_argument(
        "--recipe",
        choices=["default", "paper", "fast", "fast1"],
        default="default",
        help="fast1: the fast network in one order of the pair, trained on both (half the cost)",
    )
    p.add_argument("--hidden", help="hidden widths, e.g. 1024,512,256 (overrides the recipe)")
    p.add_argument("--epochs", type=int, help="epochs (overrides the recipe)")
    p.add_argument(
        "--features",
        choices=["pair", "midpoint", "trig", "path"],
        help="input features (overrides the recipe)",
    )
    p.add_argument("--rows", type=int, help="use only the first ROWS rows")
    p.add_argument(
        "--rank-data",
        help="a dataset of groups of short motions sharing their start (label --group-size)",
    )
    p.add_argument(
        "--rank-weight",
        type=float,
        default=0.0,
        help="weight of the ranking term on --rank-data (0: none)",
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--device", help="cpu or cuda (default: cuda when present)")
    p.add_argument("--log-every", type=int, default=1, help="print every Nth epoch's losses")
    p.add_argument("--quiet", action="store_true")
    p.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    p.set_defaults(func=_cmd_train)

    p = sub.add_parser("evaluate", help="score a checkpoint on held-out datasets")
    p.add_argument("--model", required=True, help="checkpoint folder")
    p.add_argument(
        "--data",
        required=True,
        nargs="+",
        help="dataset folders, optionally NAME=PATH; the first is drawn",
    )
    p.add_argument("--figures", help="folder for the Figure 3 and 4 PNGs")
    p.add_argument("--save", action="store_true", help="store the metrics in the checkpoint")
    p.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    p.set_defaults(func=_cmd_evaluate)

    p = sub.add_parser("benchmark", help="planners x metrics through ompl.tools.Benchmark")
    p.add_argument("--robot", required=True, help="built-in robot name")
    p.add_argument(
        "--scenes",
        nargs="+",
        required=True,
        help="generated scene names, or MotionBenchMaker folders (sceneNNNN + requestNNNN.yaml)",
    )
    p.add_argument(
        "--planners",
        default="prm,rrt,rrtconnect",
        help="of prm, prmcomponents, lazyprm, lazyprmheaviest, rrt, rrtretry, rrtconnect, "
        "rrtconnectbackoff",
    )
    p.add_argument("--metrics", default="sv,euclidean", help="of sv, prefilter, euclidean")
    p.add_argument("--time", type=float, default=5.0, help="seconds per run")
    p.add_argument("--runs", type=int, default=10, help="runs per planner and problem")
    p.add_argument(
        "--problems",
        type=int,
        default=1,
        help="problems per generated scene, seeded --seed, --seed + 1, ... (1)",
    )
    p.add_argument("--out", required=True, help="folder for logs, database and plots")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--model",
        default="fast",
        help="the SV′ network: a pretrained variant (fast, fast1, default) or a checkpoint "
        "folder (default: fast)",
    )
    _motion_args(p, "RRT and RRT-Connect (ours and OMPL's)")
    p.add_argument(
        "--no-reference",
        action="store_true",
        help="leave out OMPL's C++ PRM and RRT-Connect",
    )
    p.add_argument(
        "--skip-invalid",
        action="store_true",
        help="run the problems that pass validation and list the refused ones (default: "
        "refuse the benchmark when any problem is invalid)",
    )
    p.add_argument("--quiet", action="store_true")
    p.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    p.set_defaults(func=_cmd_benchmark)

    p = sub.add_parser("demo", help="the main job: learned SV, then planning with it")
    p.add_argument("--pairs", type=int, default=20, help="labeled motions per robot (20)")
    p.add_argument("--seeds", type=int, default=3, help="runs per planning problem (3)")
    p.add_argument("--time", type=float, default=2.0, help="seconds per planning run (2)")
    p.add_argument("--out", default="demo-output", help="folder for the plots")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    p.set_defaults(func=_cmd_demo)

    p = sub.add_parser("plan", help="plan one problem with our OMPL planners")
    _robot_arg(p)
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
        default="prm",
    )  # fmt: skip
    p.add_argument("--metric", choices=["sv", "euclidean", "prefilter"], default="sv")
    p.add_argument("--width", type=int, default=64, help="prefilter candidates per query (64)")
    p.add_argument("--time", type=float, default=5.0, help="time limit in seconds (5)")
    p.add_argument(
        "--model",
        help="checkpoint folder, or a pretrained variant (default, fast, fast1) of a built-in "
        "robot (default: default)",
    )
    _motion_args(p, "RRT and RRT-Connect")
    p.add_argument("--seed", type=int, default=0, help="seed of the scene and the planner")
    p.add_argument("--quiet", action="store_true", help="only OMPL's errors")
    p.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    p.set_defaults(func=_cmd_plan)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status (2 for bad input)."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except SVPlanningError as exc:
        print(f"sv-planning: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
