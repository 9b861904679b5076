"""`RobotSpec`: a robot described as data, from which :func:`load_robot` builds it.

A spec names a built-in robot, or a URDF with its optional SRDF, the folders that resolve
its ``package://`` mesh names, and the joints locked at fixed values, or a mesh file
(Collada, OBJ, STL) of a free-flying rigid body with the box its position stays in. It is frozen,
hashable and JSON-serialisable (:meth:`RobotSpec.to_dict`, :meth:`RobotSpec.from_dict`),
so datasets, checkpoints, worker processes and Dask tasks carry it instead of a bare name,
and each of them rebuilds the same robot.

The spec of a loaded robot (``Robot.spec``) also holds ``sha256``, a content hash of the
files the robot was built from: the URDF, the SRDF and every collision mesh the URDF loads,
as Pinocchio resolved them (the visual meshes are never read). The hash covers the files'
bytes only, not where they lie, so a moved installation keeps its hash while an edited
mesh changes it. A spec that carries a hash is checked against it when loaded
(:class:`RobotChangedError`), and a checkpoint records it to tell its robot from another
with the same joints. A mesh body's hash covers the mesh file's bytes and its position
box (:func:`mesh_hash`), so a dataset or checkpoint of one body refuses another, or the
same body in another box.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path

from ..errors import RobotDescriptionError

_SHA256 = re.compile(r"[0-9a-f]{64}")


class RobotChangedError(RobotDescriptionError):
    """The files of a robot no longer match the content hash its description recorded."""


@dataclass(frozen=True)
class RobotSpec:
    """A built-in robot by name, a URDF robot with its options, or a mesh body.

    Attributes:
        name: the built-in robot's name (``"panda"``), or the name of a URDF robot (None:
            the URDF's own robot name, filled in when loaded).
        urdf: the URDF file, as an absolute path; None for a built-in robot.
        srdf: an SRDF whose ``disable_collisions`` pairs are removed (absolute path).
        package_dirs: folders that resolve ``package://`` mesh names (absolute paths).
        locked_joints: ``(joint, value)`` pairs removed from the configuration; a value of
            None locks the joint at the middle of its limits (the loaded robot's spec
            records the value used).
        mesh: the mesh file (``.dae``, ``.obj``, ``.stl``) of a free-flying rigid body
            (:func:`sv_planning.robots.mesh.mesh_body`), as an absolute path; None otherwise.
        position_bounds: a mesh body's box, ``((xmin, ymin, zmin), (xmax, ymax, zmax))`` in
            the mesh's units: its centre stays in it. Required with ``mesh``, refused
            without.
        mesh_up: a mesh body's frame (``sv_planning.robots.mesh.read_mesh``): ``"z"`` (the
            default) the file's up axis turned to +Z, ``"y"`` OMPL.app's (Assimp's) frame.
        sha256: the content hash of the robot's files (see the module's docstring); None
            until the robot has been loaded.
    """

    name: str | None = None
    urdf: str | None = None
    srdf: str | None = None
    package_dirs: tuple[str, ...] = ()
    locked_joints: tuple[tuple[str, float | None], ...] = field(default=())
    sha256: str | None = None
    mesh: str | None = None
    position_bounds: tuple[tuple[float, float, float], tuple[float, float, float]] | None = None
    mesh_up: str | None = None

    def __post_init__(self) -> None:
        if self.name is not None and (not isinstance(self.name, str) or not self.name):
            raise RobotDescriptionError(
                f"a robot's name must be a non-empty string, got {self.name!r}"
            )
        if self.mesh is not None:
            self._check_mesh()
        elif self.position_bounds is not None or self.mesh_up is not None:
            raise RobotDescriptionError(
                f"position_bounds {self.position_bounds!r} and mesh_up {self.mesh_up!r} apply "
                "to a mesh body; give mesh too"
            )
        if self.urdf is None and self.mesh is None:
            if self.name is None:
                raise RobotDescriptionError("a robot spec needs a built-in name or a URDF path")
            if self.srdf is not None or self.package_dirs or self.locked_joints:
                raise RobotDescriptionError(
                    f"{self.name!r} is a built-in robot; srdf, package_dirs and locked_joints "
                    "apply to URDF paths"
                )
        elif self.urdf is not None:
            object.__setattr__(self, "urdf", _absolute(self.urdf, "urdf"))
        if self.srdf is not None:
            object.__setattr__(self, "srdf", _absolute(self.srdf, "srdf"))
        if isinstance(self.package_dirs, (str, os.PathLike)):
            raise RobotDescriptionError(
                f"package_dirs must be a list of folders, got the single path {self.package_dirs!r}"
            )
        object.__setattr__(
            self, "package_dirs", tuple(_absolute(p, "package_dirs") for p in self.package_dirs)
        )
        object.__setattr__(self, "locked_joints", _locked_pairs(self.locked_joints))
        if self.sha256 is not None and not (
            isinstance(self.sha256, str) and _SHA256.fullmatch(self.sha256)
        ):
            raise RobotDescriptionError(
                f"sha256 must be 64 lowercase hex digits, got {self.sha256!r}"
            )

    def _check_mesh(self) -> None:
        if self.urdf is not None:
            raise RobotDescriptionError(
                f"a robot spec is a URDF ({self.urdf}) or a mesh ({self.mesh}), not both"
            )
        if self.srdf is not None or self.package_dirs or self.locked_joints:
            raise RobotDescriptionError(
                f"mesh body {self.mesh}: srdf, package_dirs and locked_joints apply to URDF paths"
            )
        object.__setattr__(self, "mesh", _absolute(self.mesh, "mesh"))
        if self.position_bounds is None:
            raise RobotDescriptionError(
                f"mesh body {self.mesh} needs position_bounds: ((xmin, ymin, zmin), "
                "(xmax, ymax, zmax)), the box its centre stays in (--bounds on the command line)"
            )
        object.__setattr__(self, "position_bounds", check_position_bounds(self.position_bounds))
        up = "z" if self.mesh_up is None else self.mesh_up
        if up not in ("z", "y"):
            raise RobotDescriptionError(
                f"mesh body {self.mesh}: mesh_up must be 'z' (the file's up axis to +Z) or 'y' "
                f"(OMPL.app's frame), got {self.mesh_up!r}"
            )
        object.__setattr__(self, "mesh_up", up)

    @property
    def is_builtin(self) -> bool:
        """Whether this names a built-in robot (no URDF, no mesh)."""
        return self.urdf is None and self.mesh is None

    @property
    def is_mesh(self) -> bool:
        """Whether this is a mesh body (a ``mesh`` file and its ``position_bounds``)."""
        return self.mesh is not None

    def without_hash(self) -> RobotSpec:
        """The same description with no content hash (loads whatever the files hold now)."""
        return replace(self, sha256=None)

    def to_dict(self) -> dict:
        """The spec as plain JSON data; :meth:`from_dict` reads it back."""
        out: dict = {"name": self.name}
        if self.is_mesh:
            out["mesh"] = self.mesh
            out["position_bounds"] = [list(self.position_bounds[0]), list(self.position_bounds[1])]
            out["mesh_up"] = self.mesh_up
        elif not self.is_builtin:
            out["urdf"] = self.urdf
            out["srdf"] = self.srdf
            out["package_dirs"] = list(self.package_dirs)
            out["locked_joints"] = dict(self.locked_joints)
        out["sha256"] = self.sha256
        return out

    @classmethod
    def from_dict(cls, data: Mapping) -> RobotSpec:
        """Read :meth:`to_dict`'s data (``robot_spec`` also takes a name or a URDF path)."""
        if not isinstance(data, Mapping):
            raise RobotDescriptionError(
                f"a robot spec's data is a mapping (RobotSpec.to_dict), got {data!r}; "
                "robot_spec reads a built-in name or a URDF path"
            )
        known = {
            "name", "urdf", "srdf", "package_dirs", "locked_joints", "sha256", "mesh",
            "position_bounds", "mesh_up",
        }  # fmt: skip
        unknown = sorted(set(data) - known)
        if unknown:
            raise RobotDescriptionError(
                f"unknown robot spec fields {unknown}; expected some of {sorted(known)}"
            )
        return cls(**{**data, "package_dirs": tuple(data.get("package_dirs") or ())})

    def __str__(self) -> str:
        if self.is_builtin:
            return f"{self.name} (built-in)"
        if self.is_mesh:
            lo, hi = self.position_bounds
            box = " × ".join(f"[{a:g}, {b:g}]" for a, b in zip(lo, hi))
            frame = ", OMPL.app's frame" if self.mesh_up == "y" else ""
            return (
                f"{self.name or Path(self.mesh).stem} (mesh {self.mesh}{frame}, positions in {box})"
            )
        text = f"{self.name or Path(self.urdf).stem} (URDF {self.urdf}"
        if self.srdf:
            text += f", SRDF {self.srdf}"
        if self.locked_joints:
            text += ", locked " + ", ".join(
                f"{n}={v:g}" if v is not None else n for n, v in self.locked_joints
            )
        return text + ")"


def check_position_bounds(
    bounds, what: str = "position_bounds"
) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """``(lower3, upper3)`` as two tuples of floats, finite and ``lower < upper`` per axis.

    Raises:
        RobotDescriptionError: not two triples of finite numbers with lower < upper.
    """
    try:
        lower, upper = bounds
        lower = tuple(float(x) for x in lower)
        upper = tuple(float(x) for x in upper)
    except (TypeError, ValueError) as exc:
        raise RobotDescriptionError(
            f"{what} must be (lower, upper), each three numbers (x, y, z), got {bounds!r}"
        ) from exc
    if len(lower) != 3 or len(upper) != 3:
        raise RobotDescriptionError(
            f"{what} must be (lower, upper), each three numbers (x, y, z), got {bounds!r}"
        )
    for axis, lo, hi in zip("xyz", lower, upper):
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise RobotDescriptionError(
                f"{what}: {axis} from {lo} to {hi}; expected finite numbers with lower < upper"
            )
    return lower, upper


def _absolute(path, what: str) -> str:
    if not isinstance(path, (str, os.PathLike)) or not os.fspath(path):
        raise RobotDescriptionError(f"{what} must be a file or folder path, got {path!r}")
    return os.path.abspath(os.fspath(path))


def _locked_pairs(locked) -> tuple[tuple[str, float | None], ...]:
    """``{name: value}``, ``[(name, value)]`` or ``[name]`` as a tuple of pairs."""
    if locked is None:
        return ()
    if isinstance(locked, str):
        raise RobotDescriptionError(
            f"locked_joints must be a mapping of joint names to values, got the string {locked!r}"
        )
    items = locked.items() if isinstance(locked, Mapping) else locked
    pairs = []
    seen = set()
    for item in items:
        if isinstance(item, str):
            joint, value = item, None
        else:
            try:
                joint, value = item
            except (TypeError, ValueError) as exc:
                raise RobotDescriptionError(
                    f"a locked joint is a name or a (name, value) pair, got {item!r}"
                ) from exc
        if not isinstance(joint, str) or not joint:
            raise RobotDescriptionError(f"a locked joint's name must be a string, got {joint!r}")
        if joint in seen:
            raise RobotDescriptionError(f"joint {joint!r} is locked twice")
        seen.add(joint)
        if value is not None:
            try:
                value = float(value)
            except (TypeError, ValueError) as exc:
                raise RobotDescriptionError(
                    f"joint {joint!r} must be locked at a number, got {value!r}"
                ) from exc
            if not math.isfinite(value):
                raise RobotDescriptionError(
                    f"joint {joint!r} must be locked at a finite value, got {value}"
                )
        pairs.append((joint, value))
    return tuple(pairs)


def file_sha256(path: str | os.PathLike) -> str:
    """The sha256 of a file's bytes, as hex."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def content_hash(files: Iterable[tuple[str, str | os.PathLike]]) -> str:
    """The hash of ``(role, path)`` files: their roles and bytes, in order, not their paths.

    Raises:
        RobotDescriptionError: a file that cannot be read.
    """
    h = hashlib.sha256()
    for role, path in files:
        try:
            digest = file_sha256(path)
        except OSError as exc:
            raise RobotDescriptionError(f"cannot read the robot's {role} {path}: {exc}") from exc
        h.update(f"{role} {digest}\n".encode())
    return h.hexdigest()


def text_hash(text: str) -> str:
    """The hash of a built-in robot described in code (its defining numbers as text)."""
    return hashlib.sha256(text.encode()).hexdigest()


def mesh_hash(path: str | os.PathLike, position_bounds, up: str = "z") -> str:
    """The content hash of a mesh body: the mesh file's bytes and its position box.

    The sha256 of lines of text: ``mesh-body 1``, ``mesh`` and the sha256 of the file's
    bytes, ``bounds`` and the box as JSON, and for OMPL.app's frame (``up="y"``) a line
    ``up y``; the file's path does not enter it.

    Raises:
        RobotDescriptionError: a file that cannot be read.
    """
    try:
        digest = file_sha256(path)
    except OSError as exc:
        raise RobotDescriptionError(f"cannot read the robot's mesh {path}: {exc}") from exc
    lower, upper = position_bounds
    box = json.dumps([[float(x) for x in lower], [float(x) for x in upper]])
    frame = "" if up == "z" else f"up {up}\n"
    return text_hash(f"mesh-body 1\nmesh {digest}\nbounds {box}\n{frame}")
