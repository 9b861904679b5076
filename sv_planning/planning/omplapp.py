"""OMPL.app's 3D rigid-body problems: ``.cfg`` problems in, ``.path`` solutions in and out.

OMPL.app (the ``resources/3D`` folder of https://github.com/ompl/omplapp) describes a
problem in an INI file: ``[problem]`` names the robot and world meshes (Collada files
beside the ``.cfg``), the start and goal as a position (``start.x``, ``.y``, ``.z``) and
a rotation as an angle in radians about an axis (``start.theta``, ``start.axis.x``, …),
and the box the robot's position stays in (``volume.min.x`` … ``volume.max.z``);
``[benchmark]`` gives ``time_limit`` (seconds) and ``run_count``. A ``.path`` file holds
one state a line, ``x y z qx qy qz qw``.

Frames. OMPL.app reads its meshes through Assimp, which turns a Collada file's axes into
Y-up ones (``Z_UP``: ``(x, y, z) -> (x, z, -y)``); its states, volumes and paths are numbers
in that frame. :func:`read_cfg` reads the robot and the world in that frame
(:func:`~sv_planning.robots.mesh.read_mesh` with ``up="y"``; ``load_robot(mesh,
mesh_up="y")``), so a cfg's and a path's numbers are our configurations as they are. A body
read in the Z-up frame (``mesh_up="z"``, a mesh file's default) has its states turned by
``M`` = :data:`TO_OMPLAPP` in and out of a path (a state ``(p, R)`` there is
``(Mᵀ p, Mᵀ R M)`` here; :func:`robot_frame`). A state places the robot's reference point
at the position and turns the mesh about it; the reference point is the mean of the
mesh's corners as Assimp counts them (``TriangleMesh.centre``), on which our mesh body is
centred, with configuration ``(x, y, z, yaw, pitch, roll)``,
``R = Rz(yaw) Ry(pitch) Rx(roll)``, angles within ±π.

Reading a path, each rotation becomes one of the triples within the robot's bounds that
give it (the two of each rotation, ``(y, p, r)`` and ``(y + π, π − p, r + π)``, and their
shifts by 2π), chosen so that the sum of the squared steps between consecutive states is
least (:func:`unwrap_angles`): consecutive states are then near in our coordinates, and
the straight line between them is close to OMPL.app's interpolation, except where every
triple of a rotation crosses a bound at ±π (then the line between the two states is a
turn the other way round, which a path in our coordinates cannot avoid).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import SceneError
from .scene import Mesh, PlanningProblem, Pose, Scene

#: ``M``: OMPL.app's (Assimp's Y-up) coordinates of a point from ours (Z-up): ``p_o = M p``.
TO_OMPLAPP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])

#: The frame of a body whose numbers are OMPL.app's as they are.
IDENTITY = np.eye(3)


def robot_frame(robot) -> np.ndarray:
    """``M`` with OMPL.app's coordinates ``M p`` of a point ``p`` in the robot's frame.

    :data:`TO_OMPLAPP` for a Collada mesh body read Z-up (``mesh_up="z"``, Assimp turns
    it to Y-up); the identity for one read in OMPL.app's frame (``mesh_up="y"``, as
    :func:`read_cfg` reads), for OBJ and STL (both read as written) and for a robot that is
    no mesh body (the L-shape: its numbers as they are).
    """
    spec = getattr(robot, "spec", None)
    mesh = getattr(spec, "mesh", None)
    if not mesh or not str(mesh).lower().endswith(".dae"):
        return IDENTITY
    return IDENTITY if getattr(spec, "mesh_up", "z") == "y" else TO_OMPLAPP


#: The default motion-checking step of an OMPL.app problem, as a fraction of the diagonal
#: of its volume: states between which no point of the robot moves more than this (OMPL's
#: default longest valid segment, 1 % of the space's extent, spent on displacement).
WORKSPACE_FRACTION = 0.01


class ProblemFileError(SceneError):
    """An OMPL.app ``.cfg`` or ``.path`` file that is missing or malformed.

    The message names the file, and the key and line where there is one.
    """


@dataclass(frozen=True, eq=False)
class OmplAppProblem:
    """An OMPL.app problem read by :func:`read_cfg`.

    Attributes:
        problem: the world mesh as a one-obstacle scene (no obstacle when the cfg names no
            world), start and goal as ``(x, y, z, yaw, pitch, roll)``.
        robot: the mesh body of the cfg's robot, its positions bounded by the volume.
        name: the cfg's ``name`` (else the file's stem).
        path: the cfg file.
        robot_file, world_file: the meshes (``world_file`` None without a world).
        volume: ``(lo (3,), hi (3,))``, the box the robot's reference point stays in (the
            robot's position bounds).
        frame: ``M`` of the robot (:func:`robot_frame`; the identity: the cfg's robot is
            read in OMPL.app's frame).
        time_limit: ``[benchmark] time_limit`` in seconds, None when absent.
        run_count: ``[benchmark] run_count``, None when absent.
    """

    problem: PlanningProblem
    robot: object
    name: str
    path: Path
    robot_file: Path
    world_file: Path | None
    volume: tuple[np.ndarray, np.ndarray]
    frame: np.ndarray
    time_limit: float | None = None
    run_count: int | None = None

    def workspace_resolution(self) -> float:
        """The default motion-checking step: :data:`WORKSPACE_FRACTION` of the volume's diagonal."""
        lo, hi = self.volume
        return WORKSPACE_FRACTION * float(np.linalg.norm(hi - lo))


#: The sections :func:`read_cfg` reads: a key given twice in one of them is refused.
READ_SECTIONS = ("problem", "benchmark")


def _read_ini(path: Path) -> dict[str, dict[str, tuple[str, int]]]:
    """``{section: {key: (value, line)}}`` of an INI file; keys before a section are refused.

    A key repeated in a section of :data:`READ_SECTIONS` is refused; elsewhere the first
    one is kept.
    """
    if not path.is_file():
        raise ProblemFileError(f"problem file not found: {path}")
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise ProblemFileError(f"{path}: cannot be read as text ({exc})") from exc
    sections: dict[str, dict[str, tuple[str, int]]] = {}
    current, name = None, ""
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line[0] in "#;":
            continue
        if line.startswith("["):
            if not line.endswith("]") or len(line) < 3:
                raise ProblemFileError(f"{path}, line {number}: malformed section header {raw!r}")
            name = line[1:-1].strip()
            current = sections.setdefault(name, {})
            continue
        key, sep, value = line.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ProblemFileError(
                f"{path}, line {number}: expected KEY = VALUE or [section], got {raw!r}"
            )
        if current is None:
            raise ProblemFileError(f"{path}, line {number}: {key!r} comes before any [section]")
        if key in current:
            if name in READ_SECTIONS:
                raise ProblemFileError(
                    f"{path}, line {number}: [{name}] {key!r} given twice (first on line "
                    f"{current[key][1]})"
                )
            continue  # [planner] may name a planner twice (OMPL.app runs both)
        current[key] = (value.strip(), number)
    return sections


class _Section:
    """The keys of one section, read with the file's name and each key's line in errors."""

    def __init__(self, path: Path, name: str, entries: dict[str, tuple[str, int]] | None):
        self.path, self.name, self.entries = path, name, entries or {}

    def text(self, key: str, required: bool = True) -> str | None:
        if key not in self.entries:
            if required:
                raise ProblemFileError(f"{self.path}: [{self.name}] has no {key!r}")
            return None
        return self.entries[key][0]

    def number(self, key: str, required: bool = True) -> float | None:
        value = self.text(key, required)
        if value is None:
            return None
        try:
            number = float(value)
        except ValueError:
            number = math.nan
        if not math.isfinite(number):
            raise ProblemFileError(
                f"{self.path}, line {self.entries[key][1]}: [{self.name}] {key} must be a "
                f"finite number, got {value!r}"
            )
        return number

    def error(self, key: str, message: str) -> ProblemFileError:
        return ProblemFileError(
            f"{self.path}, line {self.entries[key][1]}: [{self.name}] {key}: {message}"
        )


def axis_angle_matrix(theta: float, axis) -> np.ndarray:
    """The rotation by ``theta`` radians about ``axis`` (3,), normalised; identity for 0."""
    axis = np.asarray(axis, dtype=np.float64)
    norm = float(np.linalg.norm(axis))
    if theta == 0.0:
        return np.eye(3)
    if norm < 1e-12:
        raise ValueError(f"the axis {axis.tolist()} of a rotation by {theta} rad is zero")
    return pin.AngleAxis(float(theta), axis / norm).toRotationMatrix()


def matrix_to_ypr(rotation) -> np.ndarray:
    """(yaw, pitch, roll) of ``R = Rz(yaw) Ry(pitch) Rx(roll)``, ``|pitch| ≤ π/2``."""
    roll, pitch, yaw = pin.rpy.matrixToRpy(np.asarray(rotation, dtype=np.float64))
    return np.array([yaw, pitch, roll])


def ypr_to_quaternion(ypr) -> np.ndarray:
    """The unit quaternion ``(x, y, z, w)`` of ``R = Rz(yaw) Ry(pitch) Rx(roll)``, ``w ≥ 0``."""
    yaw, pitch, roll = (float(v) for v in ypr)
    q = pin.Quaternion(pin.rpy.rpyToMatrix(roll, pitch, yaw))
    out = np.array([q.x, q.y, q.z, q.w])
    return -out if out[3] < 0 else out


def from_omplapp(position, rotation, frame=TO_OMPLAPP) -> np.ndarray:
    """Our ``(x, y, z, yaw, pitch, roll)`` of an OMPL.app state: position (3,), rotation (3, 3).

    ``frame``: ``M`` of the robot (:func:`robot_frame`).
    """
    m = np.asarray(frame, dtype=np.float64)
    position = m.T @ np.asarray(position, dtype=np.float64)
    rotation = m.T @ np.asarray(rotation, dtype=np.float64) @ m
    return np.concatenate([position, matrix_to_ypr(rotation)])


def to_omplapp(q, frame=TO_OMPLAPP) -> tuple[np.ndarray, np.ndarray]:
    """OMPL.app's position (3,) and quaternion ``(x, y, z, w)`` (``w ≥ 0``) of our ``q`` (6,)."""
    m = np.asarray(frame, dtype=np.float64)
    q = np.asarray(q, dtype=np.float64)
    yaw, pitch, roll = q[3:6]
    rotation = m @ pin.rpy.rpyToMatrix(float(roll), float(pitch), float(yaw)) @ m.T
    quat = pin.Quaternion(rotation)
    out = np.array([quat.x, quat.y, quat.z, quat.w])
    return m @ q[:3], (-out if out[3] < 0 else out)


def _pose_section(section: _Section, which: str, frame: np.ndarray) -> np.ndarray:
    """Our ``(x, y, z, yaw, pitch, roll)`` of ``start`` or ``goal``."""
    xyz = [section.number(f"{which}.{c}") for c in "xyz"]
    theta = section.number(f"{which}.theta")
    axis = [section.number(f"{which}.axis.{c}") for c in "xyz"]
    try:
        rotation = axis_angle_matrix(theta, axis)
    except ValueError as exc:
        raise section.error(f"{which}.axis.x", str(exc)) from exc
    return from_omplapp(xyz, rotation, frame)


def read_cfg(path: str | os.PathLike) -> OmplAppProblem:
    """Read an OMPL.app ``.cfg`` problem: the world, the robot, start, goal, volume, limits.

    The robot and world meshes are found beside the cfg (or at absolute paths). The robot
    is the mesh body of :func:`~sv_planning.robots.load_robot` with positions bounded by the
    volume; the world is one :class:`~sv_planning.planning.scene.Mesh` obstacle, ``world``;
    the meshes are read in OMPL.app's frame, so start and goal are the cfg's numbers.

    Raises:
        ProblemFileError: a missing or malformed cfg (the file, key and line named), a
            missing mesh file, or a start or goal position outside the volume.
    """
    from ..errors import SVPlanningError
    from ..robots import load_robot

    path = Path(path)
    sections = _read_ini(path)
    if "problem" not in sections:
        raise ProblemFileError(f"{path}: no [problem] section")
    problem = _Section(path, "problem", sections["problem"])
    bench = _Section(path, "benchmark", sections.get("benchmark"))
    robot_file = path.parent / problem.text("robot")
    if not robot_file.is_file():
        raise problem.error("robot", f"the robot mesh {robot_file} is not there")
    world_name = problem.text("world", required=False)
    world_file = path.parent / world_name if world_name else None
    if world_file is not None and not world_file.is_file():
        raise problem.error("world", f"the world mesh {world_file} is not there")
    lo = np.array([problem.number(f"volume.min.{c}") for c in "xyz"])
    hi = np.array([problem.number(f"volume.max.{c}") for c in "xyz"])
    for k, c in enumerate("xyz"):
        if not lo[k] < hi[k]:
            raise problem.error(f"volume.max.{c}", f"must exceed volume.min.{c} ({lo[k]:g}), "
                                f"got {hi[k]:g}")  # fmt: skip
    for which in ("start", "goal"):
        for k, c in enumerate("xyz"):
            value = problem.number(f"{which}.{c}")
            if not lo[k] <= value <= hi[k]:
                raise problem.error(
                    f"{which}.{c}", f"{value:g} lies outside the volume [{lo[k]:g}, {hi[k]:g}]"
                )
    frame = IDENTITY  # the meshes are read in OMPL.app's frame
    start, goal = _pose_section(problem, "start", frame), _pose_section(problem, "goal", frame)
    time_limit = bench.number("time_limit", required=False)
    if time_limit is not None and time_limit <= 0:
        raise bench.error("time_limit", f"must be a positive number of seconds, got {time_limit:g}")
    run_count = bench.number("run_count", required=False)
    if run_count is not None and (run_count < 1 or run_count != int(run_count)):
        raise bench.error("run_count", f"must be a positive whole number, got {run_count:g}")
    try:
        robot = load_robot(robot_file, position_bounds=(lo, hi), mesh_up="y")
        world = () if world_file is None else (Mesh.from_file("world", world_file, up="y"),)
    except SVPlanningError as exc:
        raise ProblemFileError(f"{path}: {exc}") from exc
    name = problem.text("name", required=False) or path.stem
    scene = Scene(world, name=name)
    return OmplAppProblem(
        problem=PlanningProblem(scene, start, goal, robot.name),
        robot=robot,
        name=name,
        path=path,
        robot_file=robot_file,
        world_file=world_file,
        volume=(lo, hi),
        frame=frame,
        time_limit=time_limit,
        run_count=None if run_count is None else int(run_count),
    )


def _candidates(ypr: np.ndarray) -> np.ndarray:
    """Every (yaw, pitch, roll) within 3π of ``ypr``'s that gives the same rotation."""
    y, p, r = ypr
    bases = np.array([[y, p, r], [y + np.pi, np.pi - p, r + np.pi]])
    shifts = 2 * np.pi * np.arange(-2, 3)
    sy, sp, sr = np.meshgrid(shifts, shifts, shifts, indexing="ij")
    shift = np.stack([sy.ravel(), sp.ravel(), sr.ravel()], axis=1)
    return (bases[:, None, :] + shift[None]).reshape(-1, 3)


def unwrap_angles(ypr, lower=None, upper=None) -> np.ndarray:
    """Angles (n, 3) of consecutive rotations, each row replaced by an equivalent triple.

    Among the (yaw, pitch, roll) within ``[lower, upper]`` (3,) (no bound where None) that
    give each row's rotation, the sequence of least total squared step (summed over
    consecutive rows, Euclidean in the angles) is chosen, by dynamic programming over
    every row's candidates; ties go to the candidate nearest the row as given.

    Raises:
        ValueError: a rotation none of whose triples lies within the bounds.
    """
    ypr = np.atleast_2d(np.asarray(ypr, dtype=np.float64))
    lower = np.full(3, -np.inf) if lower is None else np.asarray(lower, dtype=np.float64)
    upper = np.full(3, np.inf) if upper is None else np.asarray(upper, dtype=np.float64)
    tol = 1e-9
    layers = []
    for row in ypr:
        cand = _candidates(row)
        inside = ((cand >= lower - tol) & (cand <= upper + tol)).all(axis=1)
        if not inside.any():
            raise ValueError(f"no (yaw, pitch, roll) of {row.tolist()} lies within the bounds")
        cand = np.clip(cand[inside], lower, upper)
        order = np.argsort(np.linalg.norm(cand - row, axis=1), kind="stable")
        layers.append(cand[order])
    cost = np.zeros(len(layers[0]))
    back = []
    for prev, cur in zip(layers, layers[1:]):
        step = ((cur[:, None, :] - prev[None, :, :]) ** 2).sum(axis=2) + cost[None, :]
        choice = np.argmin(step, axis=1)
        back.append(choice)
        cost = step[np.arange(len(cur)), choice]
    k = int(np.argmin(cost))
    out = np.empty_like(ypr)
    for i in range(len(layers) - 1, -1, -1):
        out[i] = layers[i][k]
        if i:
            k = int(back[i - 1][k])
    return out


def _angle_bounds(robot) -> tuple[np.ndarray, np.ndarray]:
    return np.asarray(robot.lower[3:6], dtype=np.float64), np.asarray(robot.upper[3:6])


def read_path(path: str | os.PathLike, robot) -> np.ndarray:
    """The states of an OMPL.app ``.path`` file as configurations (n, 6) of ``robot``.

    One state a line, ``x y z qx qy qz qw`` in OMPL.app's frame (the quaternion
    normalised); blank lines are skipped. Each state is turned into the robot's frame
    (:func:`robot_frame`; as it is for a cfg's robot) and the angles unwrapped
    (:func:`unwrap_angles`) within the robot's bounds.

    Raises:
        ProblemFileError: a missing file, a line that is not 7 finite numbers or whose
            quaternion is zero (the file and line named), or no state at all.
    """
    path = Path(path)
    if not path.is_file():
        raise ProblemFileError(f"path file not found: {path}")
    try:
        lines = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise ProblemFileError(f"{path}: cannot be read as text ({exc})") from exc
    frame = robot_frame(robot)
    positions, angles = [], []
    for number, raw in enumerate(lines, start=1):
        fields = raw.split()
        if not fields:
            continue
        try:
            values = [float(v) for v in fields]
        except ValueError:
            values = []
        if len(values) != 7 or not all(math.isfinite(v) for v in values):
            raise ProblemFileError(
                f"{path}, line {number}: expected 7 finite numbers (x y z qx qy qz qw), "
                f"got {raw.strip()!r}"
            )
        quat = np.array(values[3:])
        if np.linalg.norm(quat) < 1e-9:
            raise ProblemFileError(f"{path}, line {number}: the quaternion {values[3:]} is zero")
        q = from_omplapp(values[:3], Pose((0, 0, 0), tuple(quat)).rotation(), frame)
        positions.append(q[:3])
        angles.append(q[3:])
    if not positions:
        raise ProblemFileError(f"{path}: holds no state")
    try:
        ypr = unwrap_angles(np.array(angles), *_angle_bounds(robot))
    except ValueError as exc:  # pragma: no cover - bounds narrower than ±π
        raise ProblemFileError(f"{path}: {exc} of {robot.name}") from exc
    return np.concatenate([np.array(positions), ypr], axis=1)


def write_path(path: str | os.PathLike, robot, configurations) -> Path:
    """Write configurations (n, 6) of ``robot`` as an OMPL.app ``.path`` file.

    One line a state, ``x y z qx qy qz qw`` in OMPL.app's frame (``qw ≥ 0``);
    :func:`read_path` reads it back.

    Raises:
        ConfigurationError: configurations of the wrong shape or outside the robot's bounds.
    """
    q = robot.check_configurations(configurations, "configurations")
    if q.shape[1] != 6:  # pragma: no cover - check_configurations knows the dof
        raise ProblemFileError(f"{path}: a .path state has 6 coordinates, got {q.shape[1]}")
    lines, frame = [], robot_frame(robot)
    for row in q:
        position, quat = to_omplapp(row, frame)
        lines.append(" ".join(repr(float(v)) for v in (*position, *quat)))
    path = Path(path)
    path.write_text("\n".join(lines) + "\n")
    return path


@dataclass(frozen=True)
class PathCheck:
    """What :func:`check_path` found on a path.

    A motion is checked twice: along the straight line in our coordinates (what our
    planners and motion validators take) and along OMPL.app's motion, the geodesic (the
    positions' line and the rotations' slerp), at the same resolution.

    Attributes:
        states: the path's states; ``motions``: its motions (``states - 1``).
        invalid_states: the indices of the states in collision.
        invalid_motions: the motions ``i -> i + 1`` whose straight line in our coordinates
            collides at the motion validator's states.
        invalid_geodesics: the motions whose geodesic collides, at states between which
            no point of the robot moves more than the validator's δ.
        bound_crossings: the motions whose straight line is far from the geodesic: its
            rotation halfway differs from slerp's by more than :data:`CROSSING_ANGLE`, as
            when every (yaw, pitch, roll) of the turn crosses a bound at ±π.
        checked_states: the states checked along the motions, both ways.
    """

    states: int
    motions: int
    invalid_states: tuple[int, ...]
    invalid_motions: tuple[int, ...]
    invalid_geodesics: tuple[int, ...]
    bound_crossings: tuple[int, ...]
    checked_states: int

    @property
    def valid(self) -> bool:
        """OMPL.app's path is valid: every state, and every motion along its geodesic."""
        return not (self.invalid_states or self.invalid_geodesics)


#: Radians by which a motion's rotation halfway may differ from the geodesic's before
#: :func:`check_path` counts its straight line as a bound crossing.
CROSSING_ANGLE = 0.5


def _rotation(ypr) -> np.ndarray:
    yaw, pitch, roll = (float(v) for v in ypr)
    return pin.rpy.rpyToMatrix(roll, pitch, yaw)


def _geodesic_states(q1, q2, radius: float, resolution: float) -> np.ndarray:
    """States along the geodesic ``q1 -> q2`` (slerp), no point moving more than ``resolution``.

    A point at most ``radius`` from the reference point moves at most ``|Δp| + radius θ``
    (θ the turn's angle); the motion is cut into that over ``resolution`` equal steps.
    """
    r1, r2 = _rotation(q1[3:]), _rotation(q2[3:])
    turn = pin.log3(r1.T @ r2)
    bound = float(np.linalg.norm(q2[:3] - q1[:3])) + radius * float(np.linalg.norm(turn))
    n = max(1, int(np.ceil(bound / resolution)))
    out = np.empty((n, 6))
    for k in range(1, n + 1):
        t = k / n
        out[k - 1, :3] = q1[:3] + t * (q2[:3] - q1[:3])
        out[k - 1, 3:] = matrix_to_ypr(r1 @ pin.exp3(t * turn))
    return out


def _radius(robot) -> float:
    """The largest distance of a vertex of the body's meshes from its reference point."""
    out = 0.0
    for g in robot.collision_model.geometryObjects:
        placement = g.placement
        points = np.asarray(g.geometry.vertices()) @ np.asarray(placement.rotation).T
        points = points + np.asarray(placement.translation)
        out = max(out, float(np.linalg.norm(points, axis=1).max()))
    return out


def check_path(setup, configurations) -> PathCheck:
    """Check every state of a path and every motion between consecutive states.

    ``setup`` is a :class:`~sv_planning.planning.setup.RobotSetup` of a mesh body. Each
    motion is checked along the straight line in our coordinates at the motion
    validator's states (:meth:`RobotSetup.interpolated`) and along OMPL.app's geodesic at
    the workspace validator's δ (else 1 % of the position bounds' diagonal), each point of
    the robot moving at most δ between checked states (:class:`PathCheck`).
    """
    robot, checker = setup.robot, setup.checker
    q = robot.check_configurations(configurations, "path")
    bad_states = tuple(int(i) for i in np.flatnonzero(~checker.valid(q)))
    validator = setup.motion_validator
    delta = validator.resolution if validator is not None else (
        WORKSPACE_FRACTION * float(np.linalg.norm(robot.upper[:3] - robot.lower[:3])))  # fmt: skip
    radius = _radius(robot)
    bad, bad_geodesic, crossings, checked = [], [], [], 0
    for i in range(len(q) - 1):
        a, b = q[i], q[i + 1]
        states = setup.interpolated(np.stack([a, b]))[1:]
        along = np.clip(_geodesic_states(a, b, radius, delta), robot.lower, robot.upper)
        checked += len(states) + len(along)
        if checker.first_collision(states) >= 0:
            bad.append(i)
        if checker.first_collision(along) >= 0:
            bad_geodesic.append(i)
        r1, r2 = _rotation(a[3:]), _rotation(b[3:])
        slerp = r1 @ pin.exp3(0.5 * pin.log3(r1.T @ r2))
        if np.linalg.norm(pin.log3(_rotation((a[3:] + b[3:]) / 2).T @ slerp)) > CROSSING_ANGLE:
            crossings.append(i)
    return PathCheck(len(q), max(0, len(q) - 1), bad_states, tuple(bad), tuple(bad_geodesic),
                     tuple(crossings), checked)  # fmt: skip
