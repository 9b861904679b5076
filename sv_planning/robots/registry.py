"""`load_robot`: the built-in robots by name, or any URDF (with optional SRDF)."""

from __future__ import annotations

import importlib.metadata
import os
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import RobotDescriptionError, UnknownRobotError
from .lshape import build_lshape
from .robot import Robot

_DATA = Path(__file__).parent / "data"

#: Panda fingers are locked fully open (the URDF's upper limit).
PANDA_FINGERS = {"panda_finger_joint1": 0.04, "panda_finger_joint2": 0.04}


def example_robot_data_share() -> Path:
    """The ``share`` folder of the installed ``example-robot-data`` distribution.

    Meshes in its URDFs are named ``package://example-robot-data/...``, so this folder is
    the package directory to give Pinocchio.
    """
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError as exc:  # pragma: no cover - a dependency
        raise RobotDescriptionError(
            "example-robot-data is not installed; `pip install example-robot-data`"
        ) from exc
    share = Path(str(dist.locate_file("cmeel.prefix/share")))
    if not (share / "example-robot-data" / "robots").is_dir():  # pragma: no cover
        raise RobotDescriptionError(f"example-robot-data has no robots folder under {share}")
    return share


def _panda() -> Robot:
    share = example_robot_data_share()
    base = share / "example-robot-data" / "robots" / "panda_description"
    return load_urdf(
        base / "urdf" / "panda.urdf",
        srdf=base / "srdf" / "panda.srdf",
        package_dirs=[share],
        locked_joints=PANDA_FINGERS,
        name="panda",
    )


def _iiwa14() -> Robot:
    return load_urdf(_DATA / "iiwa14.urdf", name="iiwa14")


BUILT_IN: dict[str, Callable[[], Robot]] = {
    "lshape": build_lshape,
    "iiwa14": _iiwa14,
    "panda": _panda,
}


def available_robots() -> list[str]:
    """Names accepted by :func:`load_robot` besides URDF paths."""
    return sorted(BUILT_IN)


def load_robot(
    name_or_path: str | os.PathLike,
    *,
    srdf: str | os.PathLike | None = None,
    package_dirs: Iterable[str | os.PathLike] | None = None,
    locked_joints: Mapping[str, float] | Iterable[str] | None = None,
    name: str | None = None,
) -> Robot:
    """Load a built-in robot by name, or a robot from a URDF file.

    Args:
        name_or_path: ``"lshape"``, ``"iiwa14"``, ``"panda"``, or the path of a URDF.
        srdf: for a URDF, an SRDF whose ``disable_collisions`` pairs are removed.
        package_dirs: folders that resolve ``package://`` mesh names.
        locked_joints: joints to remove from the configuration, as ``{name: value}``,
            or names alone to lock them at the middle of their bounds.
        name: the robot's name (default: the URDF's robot name).

    Raises:
        UnknownRobotError: a name that is not built in and no file of that name exists.
        RobotDescriptionError: a URDF/SRDF that is missing, malformed or unsupported.

    """
    key = os.fspath(name_or_path)
    if key in BUILT_IN:
        if srdf is not None or package_dirs is not None or locked_joints is not None:
            raise RobotDescriptionError(
                f"{key!r} is a built-in robot; srdf, package_dirs and locked_joints apply "
                "to URDF paths"
            )
        return BUILT_IN[key]()
    path = Path(key)
    if path.suffix.lower() not in (".urdf", ".xml") and not path.exists():
        raise UnknownRobotError(
            f"unknown robot {key!r}: expected one of {', '.join(available_robots())} or a URDF path"
        )
    return load_urdf(
        path, srdf=srdf, package_dirs=package_dirs, locked_joints=locked_joints, name=name
    )


def load_urdf(
    urdf: str | os.PathLike,
    *,
    srdf: str | os.PathLike | None = None,
    package_dirs: Iterable[str | os.PathLike] | None = None,
    locked_joints: Mapping[str, float] | Iterable[str] | None = None,
    name: str | None = None,
) -> Robot:
    """Build a :class:`Robot` from a URDF; see :func:`load_robot` for the arguments."""
    urdf = Path(urdf)
    if not urdf.is_file():
        raise RobotDescriptionError(f"URDF file not found: {urdf}")
    dirs = [os.fspath(p) for p in (package_dirs or [])] + [os.fspath(urdf.parent)]
    try:
        model = pin.buildModelFromUrdf(os.fspath(urdf))
        # collision geometry only: visual meshes are large and unused here
        collision = pin.buildGeomFromUrdf(model, os.fspath(urdf), pin.COLLISION, package_dirs=dirs)
    except (RuntimeError, ValueError, OSError) as exc:
        raise RobotDescriptionError(f"cannot parse URDF {urdf}: {exc}") from exc
    if model.njoints <= 1:
        raise RobotDescriptionError(f"URDF {urdf} has no movable joints")

    if locked_joints:
        model, collision = _lock(model, collision, locked_joints, urdf)

    collision.addAllCollisionPairs()
    _remove_adjacent_pairs(model, collision)
    if srdf is not None:
        srdf = Path(srdf)
        if not srdf.is_file():
            raise RobotDescriptionError(f"SRDF file not found: {srdf}")
        try:
            pin.removeCollisionPairs(model, collision, os.fspath(srdf))
        except (RuntimeError, ValueError, OSError) as exc:
            raise RobotDescriptionError(f"cannot parse SRDF {srdf}: {exc}") from exc

    joint_names, lower, upper = [], [], []
    for j in range(1, model.njoints):
        joint = model.joints[j]
        joint_names.append(model.names[j])
        if joint.nq == 2 and joint.nv == 1:  # continuous joint
            lo, hi = -np.pi, np.pi
        else:
            lo = float(model.lowerPositionLimit[joint.idx_q])
            hi = float(model.upperPositionLimit[joint.idx_q])
        if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
            raise RobotDescriptionError(
                f"joint {model.names[j]!r} in {urdf} has no finite limits ({lo}, {hi}); "
                "give it <limit lower=... upper=...> or lock it"
            )
        lower.append(lo)
        upper.append(hi)
    return Robot(
        name=name or model.name or urdf.stem,
        model=model,
        collision_model=collision,
        joint_names=tuple(joint_names),
        lower=np.array(lower),
        upper=np.array(upper),
        source=os.fspath(urdf),
    )


def _lock(model, collision, locked_joints, urdf):
    if isinstance(locked_joints, Mapping):
        values = dict(locked_joints)
    else:
        values = {n: None for n in locked_joints}
    q_ref = pin.neutral(model)
    ids = []
    for joint_name, value in values.items():
        if not model.existJointName(joint_name):
            names = [model.names[j] for j in range(1, model.njoints)]
            raise RobotDescriptionError(
                f"cannot lock {joint_name!r}: {urdf} has no such joint (joints: {', '.join(names)})"
            )
        j = model.getJointId(joint_name)
        joint = model.joints[j]
        if value is None:
            lo = model.lowerPositionLimit[joint.idx_q]
            hi = model.upperPositionLimit[joint.idx_q]
            value = 0.5 * (lo + hi) if np.isfinite(lo) and np.isfinite(hi) else 0.0
        if joint.nq != 1:
            raise RobotDescriptionError(f"cannot lock {joint_name!r} at a single value")
        q_ref[joint.idx_q] = float(value)
        ids.append(j)
    reduced, geoms = pin.buildReducedModel(model, [collision], ids, q_ref)
    return reduced, geoms[0]


def _remove_adjacent_pairs(model: pin.Model, collision: pin.GeometryModel) -> None:
    """Drop self-collision pairs on one joint or on a joint and its parent (always in contact)."""
    objs = collision.geometryObjects
    for k in reversed(range(len(collision.collisionPairs))):
        pair = collision.collisionPairs[k]
        a, b = objs[pair.first].parentJoint, objs[pair.second].parentJoint
        if a == b or model.parents[a] == b or model.parents[b] == a:
            collision.removeCollisionPair(pair)
