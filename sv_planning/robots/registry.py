"""`load_robot`: the built-in robots by name, any URDF (with optional SRDF), or a mesh body.

A mesh file (``.dae``, ``.obj``, ``.stl``) with ``position_bounds`` is a free-flying rigid
body (:func:`.mesh.mesh_body`); an OMPL.app problem file (``.cfg``) names its robot mesh
and the box (``volume.min``/``volume.max``) for it.
"""

from __future__ import annotations

import importlib.metadata
import json
import os
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin

from ..errors import RobotDescriptionError, UnknownRobotError
from . import lshape
from .lshape import build_lshape
from .mesh import MESH_SUFFIXES, is_mesh_path, is_omplapp_cfg, mesh_body, read_omplapp_robot
from .robot import Robot
from .spec import RobotChangedError, RobotSpec, content_hash, text_hash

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


def _panda_spheres() -> Robot:
    """The Panda with example-robot-data's primitive collision model: spheres and cylinders.

    ``panda_collision.urdf`` bounds each link by one or two capsules (a cylinder and a
    sphere at each end: 26 spheres and 13 cylinders); the kinematics, limits and SRDF are
    the Panda's. Looser than the meshes, cheaper to check.
    """
    share = example_robot_data_share()
    base = share / "example-robot-data" / "robots" / "panda_description"
    return load_urdf(
        base / "urdf" / "panda_collision.urdf",
        srdf=base / "srdf" / "panda.srdf",
        package_dirs=[share],
        locked_joints=PANDA_FINGERS,
        name="panda_spheres",
    )


def _iiwa14() -> Robot:
    return load_urdf(_DATA / "iiwa14.urdf", name="iiwa14")


def _lshape() -> Robot:
    robot = build_lshape()
    # described in code: its hash covers the numbers that define its geometry and bounds
    text = json.dumps(
        {
            "bars": [[lo.tolist(), hi.tolist()] for lo, hi in lshape.BARS],
            "position_bound": lshape.POSITION_BOUND,
            "joints": list(lshape.JOINT_NAMES),
        }
    )
    robot.spec = RobotSpec(name="lshape", sha256=text_hash(text))
    return robot


BUILT_IN: dict[str, Callable[[], Robot]] = {
    "lshape": _lshape,
    "iiwa14": _iiwa14,
    "panda": _panda,
}

#: Other collision models of the built-in robots (:data:`COLLISION_MODELS`): built-in names
#: as well, which a :class:`RobotSpec` carries, but not listed by :func:`available_robots`.
VARIANTS: dict[str, Callable[[], Robot]] = {"panda_spheres": _panda_spheres}

#: ``load_robot(name, collision=...)``: the built-in robot each collision model of a name is.
COLLISION_MODELS: dict[str, dict[str, str]] = {
    "panda": {"meshes": "panda", "spheres": "panda_spheres"},
    "iiwa14": {"primitives": "iiwa14"},
    "lshape": {"boxes": "lshape"},
}


def available_robots() -> list[str]:
    """Names accepted by :func:`load_robot` besides URDF paths."""
    return sorted(BUILT_IN)


def robot_spec(
    name_or_path: str | os.PathLike | RobotSpec | Mapping,
    *,
    srdf: str | os.PathLike | None = None,
    package_dirs: Iterable[str | os.PathLike] | None = None,
    locked_joints: Mapping[str, float] | Iterable[str] | None = None,
    name: str | None = None,
    position_bounds=None,
    mesh_up: str | None = None,
) -> RobotSpec:
    """The :class:`RobotSpec` of a built-in name, a URDF path or a mesh, with its options.

    A mesh (``.dae``, ``.obj``, ``.stl``) needs ``position_bounds``, ``(lower, upper)``
    each three numbers in the mesh's units; an OMPL.app ``.cfg`` gives its robot mesh
    (relative to the cfg's folder) with its ``volume.min``/``volume.max`` as the bounds
    (``position_bounds`` given as well replace them), read in OMPL.app's frame
    (``mesh_up="y"``, :func:`.mesh.read_mesh`); ``mesh_up`` for a mesh: ``"z"`` (default)
    or ``"y"``.

    Also takes a :class:`RobotSpec` (returned as it is) or its recorded data
    (:meth:`RobotSpec.to_dict`, as manifests and checkpoints store it).
    Takes the arguments of :func:`load_robot`; nothing is read yet (see :func:`load_robot`
    for the errors of missing or malformed files).

    Raises:
        UnknownRobotError: a name that is not built in and no file of that name exists.
        RobotDescriptionError: options for a built-in robot, or malformed options; a mesh
            without position_bounds, or bounds for a robot that is not a mesh.
    """
    options = srdf is not None or package_dirs is not None or locked_joints is not None
    if (position_bounds is not None or mesh_up is not None) and not (
        is_mesh_path(name_or_path) or is_omplapp_cfg(name_or_path)
    ):
        raise RobotDescriptionError(
            "position_bounds and mesh_up apply to a mesh body "
            f"({', '.join(MESH_SUFFIXES)} or an OMPL.app .cfg), not to {name_or_path!r}"
        )
    if isinstance(name_or_path, RobotSpec):
        if options or name is not None:
            raise RobotDescriptionError(
                f"{name_or_path} is a RobotSpec already; give srdf, package_dirs, "
                "locked_joints and name in it"
            )
        return name_or_path
    if isinstance(name_or_path, Mapping):
        if options or name is not None:
            raise RobotDescriptionError(
                "a robot spec's data (RobotSpec.to_dict) carries srdf, package_dirs, "
                "locked_joints and name in it"
            )
        return RobotSpec.from_dict(name_or_path)
    if not isinstance(name_or_path, (str, os.PathLike)):
        raise UnknownRobotError(
            f"a robot is a built-in name ({', '.join(available_robots())}), a URDF path or a "
            f"RobotSpec, got {name_or_path!r}"
        )
    key = os.fspath(name_or_path)
    if key in BUILT_IN or key in VARIANTS:
        if options or name not in (None, key):
            raise RobotDescriptionError(
                f"{key!r} is a built-in robot; srdf, package_dirs, locked_joints and name "
                "apply to URDF paths"
            )
        return RobotSpec(name=key)
    path = Path(key)
    if is_mesh_path(key) or is_omplapp_cfg(key):
        if options:
            raise RobotDescriptionError(
                f"{key}: srdf, package_dirs and locked_joints apply to URDF paths, not meshes"
            )
        return _mesh_spec(key, position_bounds, name, mesh_up)
    if path.suffix.lower() not in (".urdf", ".xml") and not path.exists():
        raise UnknownRobotError(
            f"unknown robot {key!r}: expected one of {', '.join(available_robots())} or a URDF path"
        )
    if isinstance(package_dirs, (str, os.PathLike)):
        package_dirs = [package_dirs]
    return RobotSpec(
        name=name,
        urdf=key,
        srdf=None if srdf is None else os.fspath(srdf),
        package_dirs=tuple(os.fspath(p) for p in (package_dirs or ())),
        locked_joints=locked_joints,
    )


def _mesh_spec(key: str, position_bounds, name: str | None, up: str | None) -> RobotSpec:
    """The spec of a mesh file with its bounds, or of an OMPL.app ``.cfg``'s robot."""
    if is_omplapp_cfg(key):
        problem = read_omplapp_robot(key)
        mesh = problem.mesh
        if position_bounds is None:
            position_bounds = (problem.lower, problem.upper)
        up = "y" if up is None else up
    else:
        mesh = key
    if position_bounds is None:
        raise RobotDescriptionError(
            f"mesh body {key} needs the box its centre stays in: "
            "load_robot(path, position_bounds=((xmin, ymin, zmin), (xmax, ymax, zmax))), on "
            "the command line --bounds XMIN YMIN ZMIN XMAX YMAX ZMAX (in the mesh's units), "
            "or an OMPL.app .cfg that names the mesh and its volume.min/max"
        )
    return RobotSpec(
        name=name or Path(mesh).stem, mesh=mesh, position_bounds=position_bounds, mesh_up=up
    )


def load_robot(
    name_or_path: str | os.PathLike | RobotSpec,
    *,
    srdf: str | os.PathLike | None = None,
    package_dirs: Iterable[str | os.PathLike] | None = None,
    locked_joints: Mapping[str, float] | Iterable[str] | None = None,
    name: str | None = None,
    collision: str | None = None,
    position_bounds=None,
    mesh_up: str | None = None,
) -> Robot:
    """Load a built-in robot by name, a robot from a URDF file, or one a RobotSpec describes.

    The robot's :attr:`Robot.spec` describes it, with the content hash of its files.

    Args:
        name_or_path: ``"lshape"``, ``"iiwa14"``, ``"panda"``, the path of a URDF, a mesh
            (``.dae``, ``.obj``, ``.stl``: a free-flying rigid body, see
            :func:`.mesh.mesh_body`), an OMPL.app problem (``.cfg``: its robot mesh and
            volume), or a :class:`RobotSpec` (with no further arguments). A spec that
            carries a ``sha256`` must match the files it names.
        srdf: for a URDF, an SRDF whose ``disable_collisions`` pairs are removed.
        package_dirs: folders that resolve ``package://`` mesh names.
        locked_joints: joints to remove from the configuration, as ``{name: value}``,
            or names alone to lock them at the middle of their bounds.
        name: the robot's name (default: the URDF's robot name).
        collision: for a built-in name, which collision model (:data:`COLLISION_MODELS`):
            ``load_robot("panda", collision="spheres")`` is the built-in
            ``"panda_spheres"``, the Panda bounded by spheres and cylinders (faster checks,
            looser geometry); None or the robot's own model (``"meshes"`` for the Panda)
            loads the name as it is.
        position_bounds: for a mesh, ``(lower, upper)``: the box (three numbers each, in
            the mesh's units) its centre stays in; required unless a ``.cfg`` gives it.
        mesh_up: for a mesh, its frame: ``"z"`` (default for a mesh file) the file's up
            axis to +Z, ``"y"`` OMPL.app's frame (default for a ``.cfg``).

    Raises:
        UnknownRobotError: a name that is not built in and no file of that name exists.
        RobotDescriptionError: a URDF/SRDF or package folder that is missing, malformed
            or unsupported, a mesh that cannot be found, a locked joint that the URDF
            lacks or a value outside its limits; a collision model the robot does not have.
        RobotChangedError: the spec's ``sha256`` differs from its files' hash now.

    Example:
        >>> load_robot("body.stl", position_bounds=((0, 0, 0), (10, 10, 5)))
        >>> load_robot("omplapp/resources/3D/cubicles.cfg")  # its robot and volume

    """
    if collision is not None:
        name_or_path = _collision_model(name_or_path, collision)
    spec = robot_spec(
        name_or_path,
        srdf=srdf,
        package_dirs=package_dirs,
        locked_joints=locked_joints,
        name=name,
        position_bounds=position_bounds,
        mesh_up=mesh_up,
    )
    if spec.is_mesh:
        lower, upper = spec.position_bounds
        robot = mesh_body(spec.mesh, lower, upper, name=spec.name, up=spec.mesh_up)
    elif spec.is_builtin:
        build = BUILT_IN.get(spec.name) or VARIANTS.get(spec.name)
        if build is None:
            raise UnknownRobotError(
                f"unknown built-in robot {spec.name!r}: expected one of "
                f"{', '.join(available_robots())}"
            )
        robot = build()
        robot.spec = RobotSpec(name=spec.name, sha256=robot.spec.sha256)
    else:
        robot = load_urdf(
            spec.urdf,
            srdf=spec.srdf,
            package_dirs=spec.package_dirs,
            locked_joints=dict(spec.locked_joints) or None,
            name=spec.name,
        )
    if spec.sha256 is not None and robot.spec.sha256 != spec.sha256:
        raise RobotChangedError(
            f"the files of robot {spec} changed since it was described: its "
            + ("mesh and position bounds" if spec.is_mesh else "URDF, SRDF and meshes")
            + f" hashed to {spec.sha256[:12]}..., now to {robot.spec.sha256[:12]}..."
        )
    return robot


def _collision_model(name_or_path, collision) -> str:
    """The built-in name of robot ``name_or_path`` with collision model ``collision``."""
    key = os.fspath(name_or_path) if isinstance(name_or_path, (str, os.PathLike)) else None
    if key not in COLLISION_MODELS:
        raise RobotDescriptionError(
            f"collision={collision!r} applies to the built-in robots "
            f"({', '.join(sorted(COLLISION_MODELS))}), not to {name_or_path!r}"
        )
    models = COLLISION_MODELS[key]
    if collision not in models:
        raise RobotDescriptionError(
            f"{key} has no collision model {collision!r}; expected one of {', '.join(models)}"
        )
    return models[collision]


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
    if isinstance(package_dirs, (str, os.PathLike)):
        package_dirs = [package_dirs]
    package_dirs = [os.fspath(p) for p in (package_dirs or [])]
    for folder in package_dirs:
        if not Path(folder).is_dir():
            raise RobotDescriptionError(
                f"package folder not found: {folder} (a folder that holds the packages the "
                "URDF's package:// names start with)"
            )
    if srdf is not None:
        srdf = Path(srdf)
        if not srdf.is_file():
            raise RobotDescriptionError(f"SRDF file not found: {srdf}")
    dirs = package_dirs + [os.fspath(urdf.parent)]
    try:
        model = pin.buildModelFromUrdf(os.fspath(urdf))
        # collision geometry only: visual meshes are large and unused here
        collision = pin.buildGeomFromUrdf(model, os.fspath(urdf), pin.COLLISION, package_dirs=dirs)
    except (RuntimeError, ValueError, OSError) as exc:
        hint = (
            "; give the folder its package:// names start in as package_dirs (--package-dir)"
            if "could not be found" in str(exc)
            else ""
        )
        raise RobotDescriptionError(f"cannot parse URDF {urdf}: {exc}{hint}") from exc
    if model.njoints <= 1:
        raise RobotDescriptionError(f"URDF {urdf} has no movable joints")
    # the files read, for the content hash: Pinocchio's resolved mesh paths
    files = [("urdf", urdf)] + ([("srdf", srdf)] if srdf is not None else [])
    meshes = dict.fromkeys(
        g.meshPath
        for g in collision.geometryObjects
        if isinstance(g.geometry, (coal.BVHModelBase, coal.ConvexBase))
        and Path(g.meshPath).is_file()
    )
    files += [("mesh", m) for m in meshes]

    locked = {}
    if locked_joints:
        model, collision, locked = _lock(model, collision, locked_joints, urdf)

    collision.addAllCollisionPairs()
    _remove_adjacent_pairs(model, collision)
    if srdf is not None:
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
    robot_name = name or model.name or urdf.stem
    return Robot(
        name=robot_name,
        model=model,
        collision_model=collision,
        joint_names=tuple(joint_names),
        lower=np.array(lower),
        upper=np.array(upper),
        source=os.fspath(urdf),
        spec=RobotSpec(
            name=robot_name,
            urdf=os.fspath(urdf),
            srdf=None if srdf is None else os.fspath(srdf),
            package_dirs=tuple(package_dirs),
            locked_joints=tuple(locked.items()),
            sha256=content_hash(files),
        ),
    )


def _lock(model, collision, locked_joints, urdf):
    if isinstance(locked_joints, Mapping):
        values = dict(locked_joints)
    else:
        values = {n: None for n in locked_joints}
    q_ref = pin.neutral(model)
    ids = []
    used = {}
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
        lo = float(model.lowerPositionLimit[joint.idx_q])
        hi = float(model.upperPositionLimit[joint.idx_q])
        if np.isfinite(lo) and np.isfinite(hi) and not lo - 1e-9 <= value <= hi + 1e-9:
            raise RobotDescriptionError(
                f"cannot lock {joint_name!r} at {value:g}: outside its limits [{lo:g}, {hi:g}]"
            )
        q_ref[joint.idx_q] = float(value)
        used[joint_name] = float(value)
        ids.append(j)
    reduced, geoms = pin.buildReducedModel(model, [collision], ids, q_ref)
    return reduced, geoms[0], used


def _remove_adjacent_pairs(model: pin.Model, collision: pin.GeometryModel) -> None:
    """Drop self-collision pairs on one joint or on a joint and its parent (always in contact)."""
    objs = collision.geometryObjects
    for k in reversed(range(len(collision.collisionPairs))):
        pair = collision.collisionPairs[k]
        a, b = objs[pair.first].parentJoint, objs[pair.second].parentJoint
        if a == b or model.parents[a] == b or model.parents[b] == a:
            collision.removeCollisionPair(pair)
