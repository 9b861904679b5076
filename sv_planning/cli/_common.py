"""Options shared by several subcommands: the robot, the label grid, motion checking."""

from __future__ import annotations

import argparse
import math

from ..errors import RobotDescriptionError
from ..robots import RobotSpec, available_robots, load_robot, robot_spec


def add_label_settings(p: argparse.ArgumentParser) -> None:
    """``--resolution`` and ``--steps``: the labeler's grid and interpolation."""
    p.add_argument("--resolution", type=float, default=0.025, help="cube side Δ in metres (0.025)")
    p.add_argument("--steps", type=int, default=100, help="interpolation steps N (100)")


def add_robot_args(
    p: argparse.ArgumentParser, required: bool = True, robot_help: str | None = None
) -> None:
    """``--robot`` with the options of a URDF robot: SRDF, package folders, locked joints."""
    p.add_argument(
        "--robot",
        required=required,
        help=robot_help or f"built-in robot ({', '.join(available_robots())}) or a URDF path",
    )
    p.add_argument("--srdf", help="SRDF of a URDF robot")
    p.add_argument(
        "--package-dir",
        action="append",
        dest="package_dirs",
        metavar="DIR",
        help="package:// root of a URDF robot (repeatable)",
    )
    p.add_argument(
        "--lock-joint",
        action="append",
        dest="locked_joints",
        metavar="NAME=VALUE",
        help="remove a joint of a URDF robot from the configuration, fixed at VALUE (repeatable)",
    )


def add_allow_changed_robot(p: argparse.ArgumentParser) -> None:
    """``--allow-changed-robot``: use a checkpoint whose robot's files hashed otherwise."""
    p.add_argument(
        "--allow-changed-robot",
        action="store_true",
        help="use a checkpoint although the robot's URDF, SRDF or meshes changed since it "
        "was trained (same name, joints and bounds; other content hash)",
    )


def parse_locked_joint(text: str) -> tuple[str, float]:
    """``NAME=VALUE`` as ``(name, value)``.

    Raises:
        RobotDescriptionError: not NAME=VALUE with a finite number.
    """
    joint, sep, value = str(text).partition("=")
    try:
        number = float(value)
    except ValueError:
        number = math.nan
    if not sep or not joint.strip() or not math.isfinite(number):
        raise RobotDescriptionError(
            f"--lock-joint {text!r}: expected NAME=VALUE with a finite number, "
            "e.g. panda_finger_joint1=0.04"
        )
    return joint.strip(), number


def robot_spec_of(args) -> RobotSpec:
    """The :class:`RobotSpec` that ``add_robot_args``' options describe.

    Raises:
        RobotDescriptionError: malformed ``--lock-joint``, options for a built-in robot.
        UnknownRobotError: a ``--robot`` that is neither built in nor a file.
    """
    locked = None
    if args.locked_joints:
        locked = {}
        for text in args.locked_joints:
            joint, value = parse_locked_joint(text)
            if joint in locked:
                raise RobotDescriptionError(f"--lock-joint: {joint!r} is locked twice")
            locked[joint] = value
    return robot_spec(
        args.robot, srdf=args.srdf, package_dirs=args.package_dirs, locked_joints=locked
    )


def load(args) -> object:
    """The robot that ``add_robot_args``' options describe."""
    return load_robot(robot_spec_of(args))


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
