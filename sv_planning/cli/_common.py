"""Options shared by several subcommands: the robot, the label grid, motion checking."""

from __future__ import annotations

import argparse

from ..robots import available_robots, load_robot


def add_label_settings(p: argparse.ArgumentParser) -> None:
    """``--resolution`` and ``--steps``: the labeler's grid and interpolation."""
    p.add_argument("--resolution", type=float, default=0.025, help="cube side Δ in metres (0.025)")
    p.add_argument("--steps", type=int, default=100, help="interpolation steps N (100)")


def add_robot_args(p: argparse.ArgumentParser) -> None:
    """``--robot`` with the options of a URDF robot."""
    p.add_argument(
        "--robot",
        required=True,
        help=f"built-in robot ({', '.join(available_robots())}) or a URDF path",
    )
    p.add_argument("--srdf", help="SRDF of a URDF robot")
    p.add_argument("--package-dir", action="append", dest="package_dirs", help="package:// root")


def load(args) -> object:
    """The robot that ``add_robot_args``' options describe."""
    extra = {}
    if args.srdf:
        extra["srdf"] = args.srdf
    if args.package_dirs:
        extra["package_dirs"] = args.package_dirs
    return load_robot(args.robot, **extra)


def add_motion_args(p: argparse.ArgumentParser, tree_planners: str) -> None:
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


def add_json_arg(p: argparse.ArgumentParser) -> None:
    """``--json``: one JSON object as the last line of the output."""
    p.add_argument("--json", action="store_true", help="print one JSON object as the last line")


def add_output_args(p: argparse.ArgumentParser, quiet_help: str | None = None) -> None:
    """``--quiet`` and ``--json``."""
    if quiet_help is None:
        p.add_argument("--quiet", action="store_true")
    else:
        p.add_argument("--quiet", action="store_true", help=quiet_help)
    add_json_arg(p)
