"""``sv-planning benchmark``: planners x metrics through ``ompl.tools.Benchmark``."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ._common import (
    add_allow_changed_robot,
    add_motion_args,
    add_output_args,
    add_robot_args,
    robot_spec_of,
)


def add_parser(sub) -> argparse.ArgumentParser:
    """Add ``benchmark`` and its options to the subparsers ``sub``."""
    p = sub.add_parser("benchmark", help="planners x metrics through ompl.tools.Benchmark")
    add_robot_args(
        p, required=False,
        robot_help="built-in robot or a URDF path (required unless every scene is an OMPL.app "
        ".cfg, whose robot is then the benchmark's)",
    )  # fmt: skip
    p.add_argument(
        "--scenes",
        nargs="+",
        required=True,
        help="generated scene names, MotionBenchMaker folders (sceneNNNN + requestNNNN.yaml), "
        "or OMPL.app problems (NAME.cfg; one robot for all)",
    )
    p.add_argument(
        "--planners",
        default="lazyprmheaviest,rrt,rrtconnectbackoff",
        help="of prm, prmcomponents, lazyprm, lazyprmheaviest, rrt, rrtretry, rrtconnect, "
        "rrtconnectbackoff (default: lazyprmheaviest,rrt,rrtconnectbackoff)",
    )
    p.add_argument(
        "--metrics",
        default=None,
        help="of sv, prefilter, euclidean, se3, embedding, prefilter-embedding (default: "
        "embedding,euclidean with an embedding: --model's, or the robot's pretrained one when "
        "no --model; else prefilter,euclidean; sv,euclidean with --paper)",
    )
    p.add_argument(
        "--time",
        type=float,
        default=None,
        help="seconds per run (5; the time_limit of the OMPL.app .cfg scenes when they give one)",
    )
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
        default=None,
        help="the SV′ network: a pretrained variant (fast, fast1, default) or a checkpoint "
        "folder, a pairwise network or an embedding (train --recipe embed: the embedding "
        "metric's) (default: fast1; default with --paper)",
    )
    add_allow_changed_robot(p)
    add_motion_args(p, "RRT and RRT-Connect (ours and OMPL's)")
    p.add_argument(
        "--references",
        default=None,
        help="OMPL's C++ planners run beside ours with OMPL's own distance, of prm, "
        "rrtconnect, kpiece1 (default: prm,rrtconnect; with OMPL.app .cfg scenes "
        "prm,rrtconnect,kpiece1)",
    )
    p.add_argument(
        "--no-reference",
        action="store_true",
        help="leave out OMPL's C++ planners (--references)",
    )
    p.add_argument(
        "--skip-invalid",
        action="store_true",
        help="run the problems that pass validation and list the refused ones (default: "
        "refuse the benchmark when any problem is invalid)",
    )
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        help="run the problems on a Dask LocalCluster of this many one-thread processes, "
        "at most one per core (default: one after another in this process); needs "
        "sv-planning[dask]",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run each problem as a task on this dask.distributed scheduler (tcp://host:8786), "
        "workers started with --nthreads 1, at most one per core; needs sv-planning[dask]",
    )
    add_output_args(p)
    p.set_defaults(func=run)
    return p


def settings_of(args):
    """The :class:`~sv_planning.benchmarking.BenchmarkSettings` of the parsed ``args``.

    After :func:`~sv_planning.cli._common.resolve_configuration` filled the metrics, model
    and motion checking left unset.

    Raises:
        PlanningError: an unknown planner or metric, or a count or time that is not positive.
    """
    from ..benchmarking import BenchmarkSettings

    return BenchmarkSettings(
        scenes=tuple(args.scenes), planners=tuple(args.planners.split(",")),
        metrics=tuple(args.metrics.split(",")), time_limit=args.time, runs=args.runs,
        seed=args.seed, problems=args.problems,
        references=() if args.no_reference else tuple(args.references.split(",")),
        workspace_resolution=args.workspace_resolution, planner_range=args.range,
        model=args.model,
    )  # fmt: skip


def run(args) -> int:
    """Run ``sv-planning benchmark`` with the parsed ``args``; returns the exit status."""
    from ..benchmarking import plot, plot_success, run_benchmark, summary
    from ._common import resolve_configuration

    robot = _cfg_defaults(args)
    resolve_configuration(args)
    run = run_benchmark(
        robot, settings_of(args), out=args.out, progress=not args.quiet,
        skip_invalid=args.skip_invalid, allow_changed_robot=args.allow_changed_robot,
        scheduler=args.scheduler, workers=args.workers,
    )  # fmt: skip
    db = run.database
    _report_failed(run, args.out)
    if not Path(db).is_file():  # nothing finished: nothing to summarize
        for item in run.skipped:
            print(f"skipped (refused): {item.source}: {item.reason}", file=sys.stderr)
        if args.json:
            print(json.dumps(_json(run, None, [])))
        return 1
    name = Path(db).stem  # the robot's name (--robot may be a URDF path)
    rows = summary(db)
    print(_header(name, run, args))
    _print_table(rows)
    if run.resumed:
        print(f"\nresumed: {len(run.resumed)} problem(s) whose log was there were not run again")
    if run.skipped:
        listed = Path(args.out) / "skipped.json"
        print(f"\nskipped: {len(run.skipped)} problem(s) refused (listed in {listed})")
        for item in run.skipped:
            print(f"  {item.source}: {item.reason}")
    png = plot(db, Path(args.out) / f"{name}_time.png")
    curves = plot_success(db, Path(args.out) / f"{name}_success.png")
    print(f"\ndatabase (Planner Arena): {db}\nplots: {png}, {curves}")
    if args.json:
        print(json.dumps(_json(run, str(db), rows)))
    return 1 if run.failed else 0


def _cfg_defaults(args):
    """The benchmark's robot (a spec, or the cfgs' robot), and ``--time``'s default.

    With OMPL.app ``.cfg`` scenes, ``--time`` defaults to their ``time_limit`` (refused when
    they give different ones), and without ``--robot`` the robot is theirs (every scene must
    then be a cfg); other scenes keep ``--robot`` required and 5 s.

    Raises:
        PlanningError: no ``--robot`` for scenes that are not all cfgs, or cfgs whose time
            limits differ without ``--time``.
        ProblemFileError: a cfg that cannot be read.
    """
    from ..errors import PlanningError
    from ..planning.omplapp import read_cfg

    cfgs = [s for s in args.scenes if s.endswith(".cfg") and not Path(s).is_dir()]
    read = [read_cfg(s) for s in cfgs]
    _omplapp_configuration(args, read if len(cfgs) == len(args.scenes) else [])
    if args.time is None:
        limits = {str(c.path): c.time_limit for c in read if c.time_limit is not None}
        if len(set(limits.values())) > 1:
            listed = ", ".join(f"{k}: {v:g} s" for k, v in limits.items())
            raise PlanningError(f"the .cfg scenes give different time limits ({listed}): "
                                "give --time")  # fmt: skip
        args.time = next(iter(limits.values()), 5.0)
    if args.robot is not None:
        return robot_spec_of(args)
    if not cfgs or len(cfgs) < len(args.scenes):
        raise PlanningError("benchmark needs --robot unless every --scenes entry is an OMPL.app "
                            ".cfg (whose robot is then the benchmark's)")  # fmt: skip
    args.robot = read[0].robot.name
    return read[0].robot


def _omplapp_configuration(args, cfgs) -> None:
    """The defaults OMPL.app's problems take where the options are not given.

    Motions checked every 1 % of the volume's diagonal (the cfg's
    ``workspace_resolution()``: the recommended 7 cm would be a hundredth of a body length in
    units of about a hundred), SE(3) and Euclidean distance (no network ships for their
    robots), and KPIECE1 beside OMPL's PRM and RRT-Connect, as OMPL.app benchmarks them.
    """
    if args.references is None:
        args.references = "prm,rrtconnect,kpiece1" if cfgs else "prm,rrtconnect"
    if not cfgs:
        return
    args.length_unit = "units"
    if args.workspace_resolution is None and not args.ompl_validator and not args.paper:
        args.workspace_resolution = cfgs[0].workspace_resolution()
    if args.metrics is None and args.model is None and not args.paper:
        args.metrics = "se3,euclidean"


def _report_failed(run, out: str) -> None:
    """On stderr: the problems that failed on every attempt, with their reasons."""
    if not run.failed:
        return
    listed = Path(out) / "failed.json"
    print(
        f"failed: {len(run.failed)} problem(s) failed on every attempt (listed in {listed}; "
        "the same command runs them again)",
        file=sys.stderr,
    )
    for item in run.failed:
        print(f"  {item.source}: {item.reason}", file=sys.stderr)


def _json(run, database: str | None, rows: list[dict]) -> dict:
    """The ``--json`` object: the database, its summary, and what was resumed, skipped, failed."""
    failed = [{"problem": f.source, "reason": f.reason} for f in run.failed]
    skipped = [{"problem": k.source, "reason": k.reason} for k in run.skipped]
    return {"database": database, "summary": rows, "resumed": run.resumed, "skipped": skipped,
            "failed": failed, "workers": run.workers}  # fmt: skip


def _header(name: str, run, args) -> str:
    """The line above the table: the problems, runs, motion checking, network and machine."""
    import platform
    from importlib.metadata import version

    from ..benchmarking import machine
    from ..learn.checkpoint import is_embedding_checkpoint
    from ..planning.factories import tree_range

    return (
        f"\n{name}: {args.problems} problem(s) per scene from seed {args.seed}, "
        f"{args.runs} runs per planner and problem, {args.time} s each; motions checked "
        + (
            f"every {args.workspace_resolution:g} {getattr(args, 'length_unit', 'm')} of "
            "displacement; "
            if args.workspace_resolution
            else "at C-space steps; "
        )
        + f"tree planners' range {tree_range(args.range)[0]}; "
        + (f"SV′ network {args.model}; " if run.network else "no SV′ network; ")
        + (
            "embedding: pretrained; "
            if "embedding" in args.metrics.split(",") and not is_embedding_checkpoint(args.model)
            else ""
        )
        + (
            f"{run.workers} Dask worker(s) (each experiment's host is in the database), client "
            if args.scheduler or (args.workers or 1) > 1
            else ""
        )
        + f"{machine()}, "
        f"Python {platform.python_version()}, OMPL {version('ompl')}"
    )


def _print_table(rows: list[dict]) -> None:
    """The summary's rows, one per scene and planner."""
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
