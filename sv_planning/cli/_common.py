"""Options shared by several subcommands: the robot, the label grid, motion checking."""

from __future__ import annotations

import argparse
import math

from ..errors import RobotDescriptionError
from ..robots import RobotSpec, available_robots, load_robot, robot_spec


def add_label_settings(p: argparse.ArgumentParser) -> None:
    """``--resolution``, ``--steps``, ``--decompose``: grid, interpolation, non-convex meshes."""
    p.add_argument(
        "--resolution",
        type=float,
        default=None,
        help="cube side Δ in the robot's units (default 0.025 m; a mesh body: its largest "
        "bounding-box side / 24, the paper's L-shape's 0.6 m / 0.025 m)",
    )
    p.add_argument("--steps", type=int, default=100, help="interpolation steps N (100)")
    p.add_argument(
        "--decompose",
        type=float,
        nargs="?",
        const=0.05,
        default=None,
        metavar="THRESHOLD",
        help="label each non-convex mesh as convex parts (CoACD, at this concavity threshold, "
        "0.05 if omitted; needs sv-planning[mesh]) instead of its convex hull",
    )


def decomposition_of(args):
    """The labeler's ``decompose`` for ``--decompose``: None, or the settings it names."""
    if args.decompose is None:
        return None
    from ..sweep import Decomposition

    return Decomposition(threshold=args.decompose)


def add_robot_args(
    p: argparse.ArgumentParser, required: bool = True, robot_help: str | None = None
) -> None:
    """``--robot`` with the options of a URDF robot and of a mesh body.

    A URDF's SRDF, package folders and locked joints; a mesh's ``--bounds`` and ``--mesh-up``.
    """
    p.add_argument(
        "--robot",
        required=required,
        help=robot_help
        or f"built-in robot ({', '.join(available_robots())}), a URDF path, a mesh "
        "(.dae, .obj, .stl: a free-flying rigid body; give --bounds) or an OMPL.app .cfg "
        "(its robot mesh and volume)",
    )
    p.add_argument(
        "--bounds",
        type=float,
        nargs=6,
        metavar=("XMIN", "YMIN", "ZMIN", "XMAX", "YMAX", "ZMAX"),
        help="the box a mesh robot's centre stays in, in the mesh's units (a .cfg gives its "
        "volume.min/max)",
    )
    p.add_argument(
        "--mesh-up",
        choices=("z", "y"),
        default=None,
        help="a mesh robot's frame: z, the file's up axis turned to +Z (default for a mesh), "
        "or y, OMPL.app's (Assimp's) frame (default for a .cfg)",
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
    bounds = getattr(args, "bounds", None)
    return robot_spec(
        args.robot,
        srdf=args.srdf,
        package_dirs=args.package_dirs,
        locked_joints=locked,
        position_bounds=None if bounds is None else (bounds[:3], bounds[3:]),
        mesh_up=getattr(args, "mesh_up", None),
    )


def load(args) -> object:
    """The robot that ``add_robot_args``' options describe."""
    return load_robot(robot_spec_of(args))


def label_resolution(args, robot) -> float:
    """``--resolution``, or the default Δ of ``robot`` (a Robot or a RobotSpec)."""
    from ..sweep import default_resolution

    return args.resolution if args.resolution is not None else default_resolution(robot)


def units_of(robot) -> tuple[str, str]:
    """The length and volume units the robot's numbers are in: metres, or a mesh's units."""
    spec = getattr(robot, "spec", robot)
    if isinstance(spec, RobotSpec) and spec.is_mesh:
        return "mesh units", "mesh units³"
    return "m", "m³"


#: What ``plan``, ``benchmark`` and ``demo`` run unless told otherwise: the configuration
#: docs/results.md favours, the pretrained swept-volume embedding (``models/ROBOT/embed``;
#: ``fast1``, the one-order pairwise network, reports a path's SV′), motions checked at
#: states no point of the robot moves more than 7 cm between.
RECOMMENDED = {"metric": "embedding", "model": "fast1", "workspace_resolution": 0.07}
#: The metric in place of the embedding for a robot that ships none (a URDF of the user's)
#: or when ``--model`` names a pairwise network: SV′ of that network, prefiltered.
WITHOUT_EMBEDDING = "prefilter"
#: ``--paper``: the paper's metric, exact SV′ from the paper-size network, with OMPL's own
#: motion validator (states a fixed C-space step apart).
PAPER = {"metric": "sv", "model": "default", "workspace_resolution": None}


def add_motion_args(p: argparse.ArgumentParser, tree_planners: str) -> None:
    """The metric's configuration, motion checking and ``--range`` of ``plan`` and ``benchmark``.

    ``--paper``, ``--workspace-resolution``, ``--ompl-validator`` and ``--range``; call
    :func:`resolve_configuration` on the parsed arguments.
    """
    p.add_argument(
        "--paper",
        action="store_true",
        help="the paper's configuration: exact SV′ (--metric sv) from the paper-size network "
        "(--model default), OMPL's motion validator (default: the embedding, pretrained or "
        "--model's; prefiltered SV′ of --model, fast1 unless given, for a robot without one "
        "or a pairwise --model; "
        "motions checked every 0.07 m; explicit options override either)",
    )
    p.add_argument(
        "--workspace-resolution",
        type=float,
        default=None,
        metavar="M",
        help="check motions at states no point of the robot moves more than M metres between "
        "(default 0.07)",
    )
    p.add_argument(
        "--ompl-validator",
        action="store_true",
        help="check motions with OMPL's own validator, at C-space steps (as --paper does)",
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


def resolve_configuration(args) -> None:
    """Fill the options left unset from :data:`RECOMMENDED`, or :data:`PAPER` with ``--paper``.

    Sets ``args.workspace_resolution`` (None: OMPL's validator), ``args.model``, and
    ``args.metric`` or ``args.metrics`` (the configuration's metric beside Euclidean
    distance) where the parser has them; ``args.model_given`` says whether ``--model`` was.
    The recommended metric is the embedding where ``--model`` names an embedding checkpoint,
    or is not given and the robot ships an embedding; else :data:`WITHOUT_EMBEDDING`.
    """
    from ..errors import PlanningError

    base = PAPER if args.paper else RECOMMENDED
    if args.ompl_validator and args.workspace_resolution is not None:
        raise PlanningError("give --workspace-resolution or --ompl-validator, not both")
    if args.ompl_validator:
        args.workspace_resolution = None
    elif args.workspace_resolution is None:
        args.workspace_resolution = base["workspace_resolution"]
    args.model_given = args.model is not None
    if args.model is None:
        args.model = base["model"]
    metric = base["metric"]
    if metric == "embedding" and args.model_given:  # the model named decides
        from ..learn.checkpoint import is_embedding_checkpoint

        if not is_embedding_checkpoint(args.model):
            metric = WITHOUT_EMBEDDING
    elif metric == "embedding" and not ships_embedding(args.robot):
        metric = WITHOUT_EMBEDDING
    if getattr(args, "metric", "") is None:
        args.metric = metric
    if getattr(args, "metrics", "") is None:
        args.metrics = f"{metric},euclidean"


def ships_embedding(robot: str) -> bool:
    """Whether ``--robot`` names a built-in robot with a pretrained embedding in ``models/``."""
    from ..learn.checkpoint import MODELS_DIR

    return robot in available_robots() and (MODELS_DIR / robot / "embed").is_dir()
