"""`SweptVolumeLabeler`: the voxel swept volume of a straight C-space motion.

The world is cut into cubes ``[iΔ, (i+1)Δ) × [jΔ, (j+1)Δ) × [kΔ, (k+1)Δ)``. A cube is
occupied when it intersects the robot's collision geometry at any of the N + 1
configurations ``c_n = (1 - n/N) c1 + (n/N) c2``, n = 0..N, and

    SV(c1, c2) = (number of occupied cubes) · Δ³.

This is the conservative occupancy of the paper's octree labeler (its leaves at depth
Δ). Lengths and volumes are in the robot's units: metres and m³ for the built-in and URDF
robots, the mesh's units (and their cube) for a mesh body.

The default Δ (:func:`default_resolution`) is the paper's 0.025 m for the built-in and URDF
robots; for a mesh body it is the same number of cubes per body length as the paper's
L-shape, whose largest bounding-box side is 0.6 m (0.6 / 24 = 0.025):

    Δ = (largest side of the mesh's axis-aligned bounding box) / 24.

The occupancy test is exact for boxes, spheres, capsules and convex meshes, and
conservative within Δ/250 for cylinders (see :mod:`.shapes`). A non-convex mesh is
labeled as its convex hull, or with ``decompose=True`` as convex parts (CoACD, cached)
that hold every one of its triangles (see :mod:`.decompose`).

Cost: each pose costs one interval per grid column that the shape's shadow covers, so a
label costs O(N · A / Δ²) for a robot of projected area A, plus O(Δ⁻³) bits of the
motion's bounding box to clear; ``python -m benchmarks.labeling.speed`` measures it.

Two backends compute the same labels: by default the C kernel (``_voxel.c``), one motion
at a time on one core; with ``device="cuda"`` (or ``"cpu"``) the same arithmetic in torch
(:mod:`._torch`), many motions at once. Their cube counts are identical, bit for bit.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from .._native import kernel
from ..errors import LabelerSettingsError
from ..robots.kinematics import compose
from ..robots.robot import Robot
from .decompose import Decomposition
from .shapes import Parts, pack_robot, part_mounts

#: The column rasteriser (_voxel.c), in the best build for this CPU.
_voxel = kernel("sv_planning.sweep._voxel")

#: The version of the labeling semantics, recorded with every dataset.
LABELER_VERSION = "1"

#: The paper's Δ in metres, the default for the built-in and URDF robots.
PAPER_RESOLUTION = 0.025

#: Cubes per largest body side of the default Δ for a mesh body: the paper's L-shape,
#: 0.6 m at 0.025 m.
CUBES_PER_BODY = 24

#: Motions per call into the kernel: bounds the memory of the placements array.
CHUNK = 256


@dataclass(frozen=True)
class SweepStats:
    """What one batch of labels cost: occupied cubes and cube runs written per motion."""

    cells: np.ndarray  # (n,) occupied cubes
    cells_touched: np.ndarray  # (n,) cubes written, counting repeats across poses


def default_resolution(robot) -> float:
    """The default Δ of a :class:`Robot` or a :class:`~sv_planning.robots.RobotSpec`.

    ``Δ = max_k (upper_k - lower_k) / 24`` over the axes ``k`` of a mesh body's bounding
    box (its vertices, in the mesh's units), so a mesh body is as many cubes long as the
    paper's L-shape (0.6 m / 0.025 m = 24); the paper's 0.025 m for every other robot.

    Raises:
        RobotDescriptionError: a mesh spec whose file cannot be read.
    """
    from ..robots import RobotSpec

    spec = robot if isinstance(robot, RobotSpec) else getattr(robot, "spec", None)
    if spec is None or not spec.is_mesh:
        return PAPER_RESOLUTION
    if isinstance(robot, Robot):
        points = [
            np.asarray(g.geometry.vertices()).reshape(-1, 3)
            for g in robot.collision_model.geometryObjects
            if hasattr(g.geometry, "vertices")
        ]
        points = np.vstack(points) if points else np.zeros((0, 3))
        side = float(np.ptp(points, axis=0).max()) if len(points) else 0.0
    else:
        from ..robots.mesh import read_mesh

        side = read_mesh(spec.mesh, spec.mesh_up).largest_side
    if not (np.isfinite(side) and side > 0):
        return PAPER_RESOLUTION
    return side / CUBES_PER_BODY


class SweptVolumeLabeler:
    """Swept volumes of straight-line motions on a voxel grid.

    Args:
        robot: the robot whose collision geometry sweeps.
        resolution: Δ, the cube side in the robot's units (metres; a mesh body's units);
            None: :func:`default_resolution` (0.025 m, the paper's, or a mesh body's
            largest bounding-box side / 24).
        steps: N, the motion is sampled at N + 1 configurations (paper: 100).
        device: None for the C kernel; a torch device (``"cuda"``, ``"cuda:1"``, ``"cpu"``)
            for the torch backend, which labels many motions at once and gives the same
            counts as the C kernel, bit for bit.
        batch_memory: the torch backend's scratch budget in bytes, which bounds its peak
            memory to about this much (default: 8 GiB on a GPU, 512 MiB on the CPU).
        decompose: None (the default) labels every mesh as its convex hull; True, a
            :class:`~sv_planning.sweep.decompose.Decomposition` or its ``to_dict()``
            splits each non-convex mesh into convex parts (CoACD, needs the ``mesh``
            extra; cached by the mesh's content), every cube its surface touches still
            labeled. Convex meshes and primitives are labeled as without it. Kept as
            ``self.decomposition`` (a ``Decomposition`` or None), a dataset's setting.

    Raises:
        LabelerSettingsError: a non-positive or non-finite resolution, steps < 1, or a
            device that cannot be used (torch missing, no CUDA, not a CPU or CUDA device),
            or a batch_memory below 1 MiB, or bad ``decompose`` settings.
        DecompositionError: ``decompose`` asked for and CoACD not installed (or another
            version than the settings name).

    Example:
        >>> labeler = SweptVolumeLabeler(load_robot("lshape"))
        >>> labeler.volumes(q1, q2)  # m³ (a mesh body: its units cubed)

    """

    def __init__(
        self,
        robot: Robot,
        resolution: float | None = None,
        steps: int = 100,
        device=None,
        batch_memory: int | None = None,
        decompose=None,
    ):
        if not isinstance(robot, Robot):
            raise LabelerSettingsError(f"robot must be a Robot (see load_robot), got {robot!r}")
        if resolution is None:
            resolution = default_resolution(robot)
        try:
            resolution = float(resolution)
        except (TypeError, ValueError) as exc:
            raise LabelerSettingsError(f"resolution must be a number, got {resolution!r}") from exc
        if not (np.isfinite(resolution) and resolution > 0):
            raise LabelerSettingsError(
                f"resolution must be a positive length (metres, or a mesh body's units), "
                f"got {resolution}"
            )
        if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
            raise LabelerSettingsError(f"steps must be an integer >= 1, got {steps!r}")
        self.robot = robot
        self.resolution = resolution
        self.steps = int(steps)
        self.decomposition: Decomposition | None = Decomposition.of(decompose)
        self.parts: Parts = pack_robot(robot, resolution, self.decomposition)
        self._radius = _part_radii(self.parts)
        per_motion = (self.steps + 1) * (12 * len(self.parts) + robot.dof) * 8
        if per_motion > memory_budget() // 4:
            raise LabelerSettingsError(
                f"steps={self.steps}: one motion's {self.steps + 1} placements would take "
                f"{_gib(per_motion)} of the {_gib(memory_budget())} of memory available; "
                "use fewer steps"
            )
        self._chunk = int(max(1, min(CHUNK, memory_budget() // 16 // per_motion)))
        self.device = None
        self._torch = None
        if device is not None:
            from ._torch import TorchSweep, check_memory, resolve_device

            self.device = resolve_device(device)
            memory = check_memory(batch_memory, self.device)
            self._torch = TorchSweep(robot, self.parts, resolution, self.steps, self.device, memory)
        elif batch_memory is not None:
            raise LabelerSettingsError(
                "batch_memory applies to the torch backend only; pass device='cuda' or 'cpu'"
            )

    def __repr__(self) -> str:
        device = "" if self.device is None else f", device={str(self.device)!r}"
        if self.decomposition is not None:
            device += f", decompose={self.decomposition!r}"
        return (
            f"SweptVolumeLabeler({self.robot.name!r}, resolution={self.resolution}, "
            f"steps={self.steps}{device})"
        )

    @property
    def cell_volume(self) -> float:
        """Δ³ (m³, or a mesh body's units cubed)."""
        return self.resolution**3

    # ---- placements -------------------------------------------------------------------------

    def part_placements(self, q: np.ndarray) -> np.ndarray:
        """Kernel placements of every part, (n, parts, 12): row-major rotation, translation."""
        joint, mount_rot, mount_pos = part_mounts(self.robot, self.parts)
        rot, pos = self.robot.joint_placements(q)
        rot, pos = compose(rot[:, joint], pos[:, joint], mount_rot, mount_pos)
        out = np.empty(rot.shape[:2] + (12,))
        out[..., :9] = rot.reshape(rot.shape[:2] + (9,))
        out[..., 9:] = pos
        return out

    def _motion_placements(self, q1: np.ndarray, q2: np.ndarray, steps: int) -> np.ndarray:
        path = self.robot.interpolate(q1, q2, steps)  # (m, N+1, dof)
        m, poses, dof = path.shape
        return np.ascontiguousarray(
            self.part_placements(path.reshape(-1, dof)).reshape(m, poses, -1)
        )

    # ---- volumes ----------------------------------------------------------------------------

    def stats(self, q1, q2, progress: bool = False) -> SweepStats:
        """Occupied cubes and cubes written for each motion q1[i] -> q2[i].

        Args:
            q1: start configurations (n, dof) (or (dof,)).
            q2: end configurations, same shape.
            progress: show a progress bar (tqdm).
        """
        q1, q2 = self._pairs(q1, q2)
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=len(q1), unit="label", desc=f"SV {self.robot.name}")
        if self._torch is not None:
            try:
                cells, touched = self._torch.stats(q1, q2, None if bar is None else bar.update)
            finally:
                if bar is not None:
                    bar.close()
            return SweepStats(cells=cells, cells_touched=touched)
        cells = np.empty(len(q1), dtype=np.int64)
        touched = np.empty(len(q1), dtype=np.int64)
        for lo, hi in _chunks(len(q1), self._chunk):
            place = self._motion_placements(q1[lo:hi], q2[lo:hi], self.steps)
            self._check_grid(place, lo)
            # slices of the contiguous outputs: the kernel writes into them directly
            _voxel.sweep_counts(
                self.parts.buffers, place, hi - lo, self.steps + 1, self.resolution,
                cells[lo:hi], touched[lo:hi],
            )  # fmt: skip
            if bar is not None:
                bar.update(hi - lo)
        if bar is not None:
            bar.close()
        return SweepStats(cells=cells, cells_touched=touched)

    def counts(self, q1, q2) -> np.ndarray:
        """Occupied-cube counts (int64) for each motion q1[i] -> q2[i]."""
        return self.stats(q1, q2).cells

    def volumes(self, q1, q2, progress: bool = False) -> np.ndarray:
        """Swept volumes of a batch of motions, float64 (n,) in m³ (a mesh body: units³).

        See :meth:`stats`.
        """
        return self.stats(q1, q2, progress).cells * self.cell_volume

    def volume(self, q1, q2) -> float:
        """Swept volume of the motion q1 -> q2 (each (dof,)), m³ (a mesh body: units³)."""
        q1 = np.asarray(q1, dtype=np.float64)
        q2 = np.asarray(q2, dtype=np.float64)
        for what, q in (("q1", q1), ("q2", q2)):
            if q.ndim != 1:
                self.robot.check_configurations(q, what)
                raise LabelerSettingsError(
                    f"volume() takes one motion; use volumes() for {what} of shape {q.shape}"
                )
        return float(self.volumes(q1, q2)[0])

    def pose_volume(self, q) -> float:
        """Voxelized volume of the robot standing still at ``q``: SV(q, q)."""
        return self.volume(q, q)

    # ---- cells ------------------------------------------------------------------------------

    def cells(self, q1, q2=None) -> np.ndarray:
        """Integer indices (i, j, k) of the occupied cubes of one motion, shape (m, 3).

        Cube (i, j, k) is ``[iΔ, (i+1)Δ) × [jΔ, (j+1)Δ) × [kΔ, (k+1)Δ)``. With ``q2``
        omitted, the cubes of the single configuration ``q1``. Rows are sorted.
        """
        q2 = q1 if q2 is None else q2
        a, b = self._pairs(q1, q2)
        if len(a) != 1:
            raise LabelerSettingsError(f"cells() takes one motion, got {len(a)}")
        if self._torch is not None:
            return self._torch.cells(a, b)
        place = self._motion_placements(a, b, self.steps)[0]
        self._check_grid(place[None], 0)
        (i0, j0, k0), (ni, nj, nk), words, raw, count = _voxel.sweep_grid(
            self.parts.buffers, np.ascontiguousarray(place), self.steps + 1, self.resolution
        )
        bits = np.unpackbits(
            np.frombuffer(raw, dtype="<u8").view(np.uint8), bitorder="little"
        ).reshape(ni, nj, words * 64)[:, :, :nk]
        idx = np.argwhere(bits) + np.array([i0, j0, k0])
        assert len(idx) == count
        return idx

    # ---- helpers ----------------------------------------------------------------------------

    def grid_bytes(self, place: np.ndarray) -> np.ndarray:
        """An upper bound of the kernel's bitmap for each motion of ``place`` (m, N+1, P * 12).

        The bitmap covers the motion's bounding box, one bit per cube, 64 cubes of a column
        per word; the box is bounded here by each part's enclosing ball about its origin.
        """
        pos = place.reshape(place.shape[0], place.shape[1], -1, 12)[..., 9:]  # (m, N+1, P, 3)
        r = self._radius[None, None, :, None]
        lo = (pos - r).min(axis=(1, 2))
        hi = (pos + r).max(axis=(1, 2))
        n = np.ceil((hi - lo) / self.resolution) + 4  # the kernel's margins
        return n[:, 0] * n[:, 1] * np.ceil(n[:, 2] / 64) * 8

    def _check_grid(self, place: np.ndarray, first: int) -> None:
        need = self.grid_bytes(place)
        budget = memory_budget()
        k = int(np.argmax(need))
        if need[k] > budget // 2:
            raise LabelerSettingsError(
                f"resolution={self.resolution:g} m: the grid of motion {first + k} would take "
                f"up to {_gib(need[k])} of the {_gib(budget)} of memory available; "
                "use a coarser resolution"
            )

    def _pairs(self, q1, q2) -> tuple[np.ndarray, np.ndarray]:
        a = self.robot.check_configurations(q1, "q1")
        b = self.robot.check_configurations(q2, "q2")
        if a.shape != b.shape:
            raise LabelerSettingsError(
                f"q1 and q2 must hold the same number of configurations, got {len(a)} and {len(b)}"
            )
        return a, b


def check_device(device):
    """The torch device that ``device`` names, or a LabelerSettingsError saying why not."""
    from ._torch import resolve_device

    return resolve_device(device)


def memory_budget() -> int:
    """Bytes of memory available now (``MemAvailable`` on Linux, else physical memory)."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return int(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (AttributeError, OSError, ValueError):  # pragma: no cover - not POSIX
        return 8 << 30


def _gib(n: float) -> str:
    return f"{n / 2**30:.3g} GiB"


def _part_radii(parts: Parts) -> np.ndarray:
    """Each part's enclosing radius about its own origin (its sphere, or farthest vertex)."""
    kind, radius, vert_off, verts = parts.buffers[:4]
    out = np.asarray(radius, dtype=np.float64).copy()
    for p in range(len(parts)):
        v = verts[vert_off[p] : vert_off[p + 1]]
        if len(v):
            out[p] = max(out[p], float(np.linalg.norm(v, axis=1).max()))
    return out


def _chunks(n: int, size: int) -> Iterator[tuple[int, int]]:
    for lo in range(0, n, size):
        yield lo, min(n, lo + size)
