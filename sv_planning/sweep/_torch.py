"""The labeler's torch backend: the column rasteriser of ``_voxel.c``, batched over motions.

The C kernel labels one motion at a time, pose by pose, column by column. Here the same
arithmetic runs on whole tensors: all poses of a chunk of motions at once for one part,
then every row of grid columns those poses cover, then every column. Only the loops over
parts and over memory-bounded chunks are in Python.

Bit for bit the C kernel's results, on purpose. Every formula of ``_voxel.c`` is repeated
with the same operations in the same order, in float64, one IEEE operation at a time (the C
is compiled with ``-std=c11``, so it contracts nothing into fused multiply-adds either); the
cube indices are rounded the same way (``ceil`` / ``floor`` of ``x / Δ - 1/2``). What differs
is only the order of exact operations: minima and maxima, and the union, which is formed
exactly from sorted runs of cubes (:class:`_Union`) instead of in a bitmap. The lower
bounds on z are negated as in the C, which changes nothing (``-(a - b) == b - a`` in IEEE
arithmetic) but keeps the code line for line. Two details keep CUDA exact as well: every
division is by a tensor on the device (CUDA computes ``x / python_float`` as
``x * (1 / D)``), and nothing uses fused kernels (``addcmul``, ``lerp``, ``torch.compile``).

The placements come from the same code as the C path's (:mod:`..robots.kinematics`),
run on tensors; the path of eq. (1) and the joints' sines and cosines are numpy's, computed
on the host and copied over, so that the placements are bit-identical too.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from ..errors import LabelerSettingsError
from ..robots.kinematics import chain_placements, compose
from ..robots.robot import Robot
from .shapes import KIND_SPHERE, Parts, part_mounts

#: Default scratch memory of one chunk, bytes: the peak use stays near this.
DEFAULT_MEMORY = {"cpu": 512 << 20, "cuda": 8 << 30}

#: Of the budget, the share for the union of a group of motions.
_UNION_SHARE = 0.4
#: Of the budget, the share for the temporaries of one step (placement, rows, columns).
_STEP_SHARE = 0.15
#: Bytes the union keeps per grid column of a motion: its runs, two for a typical column.
_UNION_BYTES = 48
#: Bytes per pending run while the union merges (keys, ends and the sort's temporaries).
_MERGE_BYTES = 96


def resolve_device(device):
    """The torch device for ``device``, or a LabelerSettingsError saying why it cannot be used.

    Args:
        device: ``"cpu"``, ``"cuda"``, ``"cuda:N"`` or a ``torch.device``.

    Raises:
        LabelerSettingsError: torch is not installed, the name is not a device, the device is
            neither a CPU nor a CUDA GPU, or CUDA (or GPU N) is not available.

    """
    choices = "None (the C kernel), 'cpu' or 'cuda'/'cuda:N' (the torch backend)"
    try:
        import torch
    except ImportError as exc:
        raise LabelerSettingsError(
            f"device={device!r} selects the torch backend, but torch is not installed "
            "(pip install torch==2.13.0); use device=None for the C kernel"
        ) from exc
    if not isinstance(device, (str, torch.device)):
        raise LabelerSettingsError(f"device must be {choices}, got {device!r}")
    try:
        dev = torch.device(device)
    except (RuntimeError, ValueError) as exc:
        raise LabelerSettingsError(f"device must be {choices}, got {device!r}") from exc
    if dev.type not in ("cpu", "cuda"):
        raise LabelerSettingsError(f"device must be {choices}, got {device!r} ({dev.type})")
    if dev.type == "cuda":
        if not torch.cuda.is_available():
            built = "built without CUDA" if torch.version.cuda is None else "sees no CUDA GPU"
            raise LabelerSettingsError(
                f"device={device!r} asks for a CUDA GPU, but this torch {torch.__version__} "
                f"{built}; use device='cpu' (torch) or device=None (the C kernel)"
            )
        count = torch.cuda.device_count()
        if dev.index is not None and dev.index >= count:
            raise LabelerSettingsError(
                f"device={device!r}: there are {count} CUDA GPUs, numbered 0 to {count - 1}"
            )
        if dev.index is None:
            dev = torch.device("cuda", torch.cuda.current_device())
    return dev


def check_memory(memory, device) -> int:
    """The scratch budget in bytes: ``memory`` checked, or the device type's default."""
    if memory is None:
        return DEFAULT_MEMORY[device.type]
    if isinstance(memory, bool) or not isinstance(memory, (int, np.integer)) or memory < 1 << 20:
        raise LabelerSettingsError(
            f"batch_memory must be a number of bytes >= 1 MiB (or None for "
            f"{DEFAULT_MEMORY[device.type] >> 20} MiB on {device.type}), got {memory!r}"
        )
    return int(memory)


@dataclass(frozen=True)
class _Shape:
    """One part on the device: a sphere's radius, or a polytope's vertices, facets, edges."""

    sphere: bool
    radius: float = 0.0
    verts: object = None  # (V, 3) float64
    faces: object = None  # (F, 4) float64: unit normal, offset
    edges: object = None  # (4, E) int64: vertex a, vertex b, face 1, face 2

    def row_bytes(self) -> int:
        """Rough scratch bytes per pose while its half-spaces are built."""
        if self.sphere:
            return 64
        v, f, e = len(self.verts), len(self.faces), self.edges.shape[1]
        candidates = f + 4 + 3 * e // 4  # facets, the cube's sides, silhouettes (generously)
        return 8 * (4 * v + 8 * f + 4 * e + 12 * candidates)


@dataclass(frozen=True)
class _Planes:
    """The half-spaces of P + B for rows of poses, as (A, B, C) triples of (rows, K) tensors.

    ``up``: z <= A - B cx - C cy; ``down``: z >= A - B cx - C cy; ``flat``: B cx + C cy <= A.
    ``lo``, ``hi``: P's extent, per axis (rows,).
    """

    lo: list
    hi: list
    up: tuple
    down: tuple
    flat: tuple


class _Union:
    """The exact union of cube runs over a group of motions: per column, sorted disjoint runs.

    The C kernel ORs each run into a bitmap over the motion's box. Here a run is a key, its
    column's number times ``span`` plus its first cube, and its last cube (cubes counted from
    the box's first). Runs are buffered, then sorted by key; a running maximum of the last
    cubes (itself sorted by column first, so it never reaches into the next column) finds
    where a run starts after a gap, and overlapping or touching runs are joined. Integers
    only: the count of cubes is exact, and the memory grows with the columns swept (Δ⁻²),
    not with the box (Δ⁻³).
    """

    def __init__(self, torch, i0, j0, k0, ni, nj, nk, limit: int):
        self.torch = torch
        self.i0, self.j0, self.k0, self.nj, self.nk = i0, j0, k0, nj, nk
        columns = ni * nj
        self.first_column = torch.cumsum(columns, 0) - columns
        # runs end at nk - 1 at most, so one column's runs never reach the next's keys
        self.span = int(nk.max()) + 2
        if int(columns.sum()) * self.span >= 1 << 62:
            raise LabelerSettingsError("motions too large for one union: the keys would overflow")
        self.limit = limit
        device = i0.device
        self.keys = torch.zeros(0, dtype=torch.int64, device=device)
        self.ends = torch.zeros(0, dtype=torch.int64, device=device)
        self.pending: list = []
        self.waiting = 0
        self.touched = torch.zeros(len(i0), dtype=torch.int64, device=device)

    def add(self, motion, i, j, k0, k1) -> None:
        """Runs k0..k1 (absolute cube indices, k0 <= k1) of columns (i, j) of ``motion``."""
        self.touched.index_add_(0, motion, k1 - k0 + 1)
        column = self.first_column[motion] + (i - self.i0[motion]) * self.nj[motion]
        column = column + (j - self.j0[motion])
        base = self.k0[motion]
        self.pending.append((column * self.span + (k0 - base), k1 - base))
        self.waiting += len(motion)
        if self.waiting > self.limit:
            self.merge()

    def merge(self) -> None:
        """Join the pending runs into the sorted disjoint runs."""
        torch = self.torch
        if not self.pending:
            return
        keys = torch.cat([self.keys] + [k for k, _ in self.pending])
        ends = torch.cat([self.ends] + [e for _, e in self.pending])
        self.pending, self.waiting = [], 0
        keys, order = torch.sort(keys)
        ends = ends[order]
        base = keys // self.span * self.span
        reach, _ = torch.cummax(base + ends, 0)
        before = torch.cat([reach.new_full((1,), -2), reach[:-1] - base[1:]])  # last cube so far
        start = keys - base > before + 1  # a gap before this run: it starts a new one
        last = torch.cat([start[1:], start.new_ones(1)])
        self.keys, self.ends = keys[start], (reach - base)[last]

    def counts(self):
        """Occupied cubes per motion (int64)."""
        torch = self.torch
        self.merge()
        column = self.keys // self.span
        length = self.ends - (self.keys - column * self.span) + 1
        motion = torch.searchsorted(self.first_column, column, right=True) - 1
        out = torch.zeros(len(self.i0), dtype=torch.int64, device=self.keys.device)
        return out.index_add_(0, motion, length)

    def cells(self):
        """Indices (i, j, k) of the occupied cubes of the group's only motion, sorted."""
        torch = self.torch
        self.merge()
        column = self.keys // self.span
        first = self.keys - column * self.span
        owner, offset = _expand(torch, self.ends - first + 1)
        column = column[owner]
        i = self.i0[0] + column // self.nj[0]
        j = self.j0[0] + column % self.nj[0]
        k = self.k0[0] + first[owner] + offset
        return torch.stack([i, j, k], dim=1)


class TorchSweep:
    """The C kernel's labels, computed with torch on ``device`` in memory-bounded chunks.

    Args:
        robot: the robot.
        parts: its packed parts (as for the C kernel).
        resolution: Δ.
        steps: N.
        device: a torch device (see :func:`resolve_device`).
        memory: scratch budget in bytes.

    """

    def __init__(
        self, robot: Robot, parts: Parts, resolution: float, steps: int, device, memory: int
    ):
        import torch

        self.torch = torch
        self.robot = robot
        self.steps = steps
        self.device = device
        self.memory = memory
        self.resolution = resolution
        self.h = 0.5 * resolution  # as the C: h = 0.5 * D
        # a device tensor, never a Python float, as divisor: see the module's docstring
        self.delta = torch.tensor(resolution, dtype=torch.float64, device=device)

        def f64(a):
            return torch.as_tensor(np.ascontiguousarray(a, dtype=np.float64), device=device)

        def i64(a):
            return torch.as_tensor(np.asarray(a, dtype=np.int64), device=device)

        self.joints = robot.kinematics.converted(f64)
        self.njoints = len(self.joints)
        self.eye = f64(np.eye(3))
        joint, mount_rot, mount_pos = part_mounts(robot, parts)
        self.mount_joint = i64(joint)
        self.mount_rot, self.mount_pos = f64(mount_rot), f64(mount_pos)
        kind, radius, vert_off, verts, face_off, faces, edge_off, edges = parts.buffers
        self.shapes: list[_Shape] = []
        for p in range(len(parts)):
            if kind[p] == KIND_SPHERE:
                self.shapes.append(_Shape(sphere=True, radius=float(radius[p])))
                continue
            self.shapes.append(
                _Shape(
                    sphere=False,
                    verts=f64(verts[vert_off[p] : vert_off[p + 1]]),
                    faces=f64(faces[face_off[p] : face_off[p + 1]]),
                    edges=i64(edges[edge_off[p] : edge_off[p + 1]].T),
                )
            )
        poses = steps + 1
        # placements and their forward-kinematics temporaries, per motion
        self._motion_bytes = 8 * poses * (12 * (len(self.shapes) + 2) * 4 + 48 * self.njoints)

    # ---- the public entry points -------------------------------------------------------------

    def stats(
        self, q1: np.ndarray, q2: np.ndarray, progress: Callable[[int], None] | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Occupied cubes and cubes written per motion, int64 (n,) each, as the C kernel."""
        n = len(q1)
        cells = np.empty(n, dtype=np.int64)
        touched = np.empty(n, dtype=np.int64)
        chunk = max(1, int(_STEP_SHARE * self.memory) // self._motion_bytes)
        for lo in range(0, n, chunk):
            hi = min(n, lo + chunk)
            for a, b, union in self._unions(q1[lo:hi], q2[lo:hi]):
                cells[lo + a : lo + b] = union.counts().cpu().numpy()
                touched[lo + a : lo + b] = union.touched.cpu().numpy()
            if progress is not None:
                progress(hi - lo)
        return cells, touched

    def cells(self, q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
        """Indices (i, j, k) of the occupied cubes of one motion, (m, 3) int64, sorted."""
        ((_, _, union),) = list(self._unions(q1, q2))
        return union.cells().cpu().numpy()

    # ---- placements ----------------------------------------------------------------------------

    def placements(self, path: np.ndarray):
        """Rotations (n, P, 9) and translations (n, P, 3) of every part at configurations (n, dof).

        The operations of ``SweptVolumeLabeler.part_placements`` on numpy arrays, so its bits:
        the joints' placements (:func:`chain_placements`), then each part's mount.
        """
        torch = self.torch
        n = len(path)
        sines, cosines = self.robot.kinematics.trig(path)
        q, sines, cosines = (torch.as_tensor(a, device=self.device) for a in (path, sines, cosines))
        rot = torch.empty((n, self.njoints + 1, 3, 3), dtype=torch.float64, device=self.device)
        pos = torch.empty((n, self.njoints + 1, 3), dtype=torch.float64, device=self.device)
        chain_placements(self.joints, q, sines, cosines, self.eye, rot, pos)
        j = self.mount_joint
        r, p = compose(rot[:, j], pos[:, j], self.mount_rot, self.mount_pos)
        return r.reshape(n, -1, 9), p

    # ---- one chunk of motions ------------------------------------------------------------------

    def _unions(self, q1: np.ndarray, q2: np.ndarray) -> Iterator[tuple[int, int, _Union]]:
        """Rasterise the motions q1[i] -> q2[i], a group of motions at a time.

        Yields:
            (a, b, union): motions a..b-1 of the chunk and the union of their cubes.
        """
        torch = self.torch
        path = self.robot.interpolate(q1, q2, self.steps)  # numpy's eq. (1), as the C path
        m, poses, dof = path.shape
        rot, pos = self.placements(path.reshape(-1, dof))
        parts = len(self.shapes)
        rot = rot.reshape(m, poses, parts, 9)
        pos = pos.reshape(m, poses, parts, 3)
        # a part whose placement has the same bits as at the previous pose is skipped, as the
        # C kernel's memcmp does: it adds no cube, and its runs are not counted as written
        bits = torch.cat([rot, pos], dim=-1).view(torch.int64)
        moved = torch.ones((m, poses, parts), dtype=torch.bool, device=self.device)
        moved[:, 1:] = (bits[:, 1:] != bits[:, :-1]).any(-1)
        del bits
        lo, hi = self._motion_box(rot, pos)
        h, first, last = self.h, self._first_cube, self._last_cube
        dims = []
        for a in range(3):  # grid_prepare: the box of all poses, one cube of margin
            start = first(lo[:, a] - h) - 1
            dims.append((start, last(hi[:, a] + h) + 2 - start))
        (i0, ni), (j0, nj), (k0, nk) = dims
        share = int(_UNION_SHARE * self.memory)
        pending = max(1, int(_STEP_SHARE * self.memory) // _MERGE_BYTES)
        for a, b in _spans((ni * nj).cpu().numpy(), max(1, share // _UNION_BYTES)):
            union = _Union(
                torch, i0[a:b], j0[a:b], k0[a:b], ni[a:b], nj[a:b], nk[a:b], limit=pending
            )
            for p, shape in enumerate(self.shapes):
                motion, pose = torch.nonzero(moved[a:b, :, p], as_tuple=True)
                r = rot[a:b][motion, pose, p]
                t = pos[a:b][motion, pose, p]
                rows = max(1, int(_STEP_SHARE * self.memory) // shape.row_bytes())
                for s in range(0, len(motion), rows):
                    e = s + rows
                    if shape.sphere:
                        self._sphere(shape, r[s:e], t[s:e], motion[s:e], union)
                    else:
                        self._polytope(shape, r[s:e], t[s:e], motion[s:e], union)
            yield a, b, union

    def _motion_box(self, rot, pos):
        """Lower and upper corners (m, 3) of each motion's poses, as grid_prepare finds them."""
        torch = self.torch
        m, poses, parts, _ = rot.shape
        lo = torch.full((m, 3), torch.inf, dtype=torch.float64, device=self.device)
        hi = torch.full((m, 3), -torch.inf, dtype=torch.float64, device=self.device)
        for p, shape in enumerate(self.shapes):
            r, t = rot[:, :, p].reshape(-1, 9), pos[:, :, p].reshape(-1, 3)
            if shape.sphere:
                part_lo, part_hi = t - shape.radius, t + shape.radius
            else:
                rows = max(1, int(_STEP_SHARE * self.memory) // shape.row_bytes())
                spans = [
                    self._extent(shape.verts, r[s : s + rows], t[s : s + rows])
                    for s in range(0, len(r), rows)
                ]
                part_lo = torch.cat([x for x, _ in spans])
                part_hi = torch.cat([x for _, x in spans])
            lo = torch.minimum(lo, part_lo.reshape(m, poses, 3).amin(1))
            hi = torch.maximum(hi, part_hi.reshape(m, poses, 3).amax(1))
        return lo, hi

    # ---- the C kernel's formulas ---------------------------------------------------------------

    def _first_cube(self, x):
        """``first_cube``: ceil(x / Δ - 1/2) as int64."""
        return self.torch.ceil(x / self.delta - 0.5).long()

    def _last_cube(self, x):
        """``last_cube``: floor(x / Δ - 1/2) as int64."""
        return self.torch.floor(x / self.delta - 0.5).long()

    def _centre(self, index):
        """The centre (i + 1/2) Δ of cube row or column ``index``."""
        return (index.double() + 0.5) * self.delta

    @staticmethod
    def _world(verts, r, t):
        """Vertices in the world, one (rows, V) tensor per axis: R p + t as the C sums it."""
        return [
            ((r[:, 3 * a, None] * verts[:, 0] + r[:, 3 * a + 1, None] * verts[:, 1])
             + r[:, 3 * a + 2, None] * verts[:, 2]) + t[:, a, None]
            for a in range(3)
        ]  # fmt: skip

    def _extent(self, verts, r, t):
        w = self._world(verts, r, t)
        torch = self.torch
        return (
            torch.stack([x.amin(1) for x in w], dim=1),
            torch.stack([x.amax(1) for x in w], dim=1),
        )

    def _polytope(self, shape: _Shape, r, t, motion, union: _Union) -> None:
        """``raster_polytope`` for many poses (rows of ``r``, ``t``) of one polytope."""
        torch = self.torch
        h, inf = self.h, torch.inf
        planes = self._halfspaces(shape, r, t)
        lo, hi = planes.lo, planes.hi
        ztop, zbot = hi[2] + h, lo[2] - h
        ia, ib = self._first_cube(lo[0] - h), self._last_cube(hi[0] + h)
        ja, jb = self._first_cube(lo[1] - h), self._last_cube(hi[1] + h)
        nrow = torch.where((ib >= ia) & (jb >= ja), ib - ia + 1, 0)
        # rows of columns: the shadow of P + B on row i is one interval of y, cut by every
        # vertical plane B cx + C cy <= A
        f_a, f_b, f_c = planes.flat
        f_tiny = 1e-12 * (f_b.abs() + f_c.abs())
        widths = f_a.shape[1] + planes.up[0].shape[1] + planes.down[0].shape[1]
        step = max(1, int(_STEP_SHARE * self.memory) // 8)  # float64 elements
        for s, e in _spans((nrow * widths * 6).cpu().numpy(), step):
            pose, offset = _expand(torch, nrow[s:e])
            pose = pose + s
            i = ia[pose] + offset
            cx = self._centre(i)
            rest = f_a[pose] - f_b[pose] * cx[:, None]
            fc, tiny = f_c[pose], f_tiny[pose]
            above, below = fc > tiny, fc < -tiny
            ratio = rest / fc
            y_hi = torch.where(above, ratio, inf).amin(1)
            y_lo = torch.where(below, ratio, -inf).amax(1)
            empty = (~above & ~below & (rest < 0)).any(1)
            del rest, fc, tiny, above, below, ratio
            # column_range
            j0 = torch.where(y_lo == -inf, ja[pose], self._first_cube(_finite(torch, y_lo)))
            j1 = torch.where(y_hi == inf, jb[pose], self._last_cube(_finite(torch, y_hi)))
            j0 = torch.maximum(j0, ja[pose])
            j1 = torch.minimum(j1, jb[pose])
            ncol = torch.where(~empty & ~(y_lo > y_hi), (j1 - j0 + 1).clamp(min=0), 0)
            # the rows that have columns, widest first, so that padding a run of them to one
            # width wastes little
            keep = torch.nonzero(ncol > 0).squeeze(1)
            ncol, order = torch.sort(ncol[keep], descending=True)
            keep = keep[order]
            pose, i, cx, j0 = pose[keep], i[keep], cx[keep], j0[keep]
            self._columns(planes, pose, i, cx, j0, ncol, ztop, zbot, motion, union)

    def _columns(self, planes, pose, i, cx, j0, ncol, ztop, zbot, motion, union: _Union) -> None:
        """The z-interval of P + B over every column of the rows (i, from j0, ncol columns)."""
        torch = self.torch
        (u_a, u_b, u_c), (d_a, d_b, d_c) = planes.up, planes.down
        # along the row only cy varies: fold cx into each plane once (lower bounds negated)
        ua = u_a[pose] - u_b[pose] * cx[:, None]
        da = -(d_a[pose] - d_b[pose] * cx[:, None])
        uc, dc = u_c[pose], -d_c[pose]
        depth = max(1, ua.shape[1] + da.shape[1])
        step = max(1, int(_STEP_SHARE * self.memory) // 24)  # three float64 temporaries
        widths = ncol.cpu().numpy()
        s = 0
        while s < len(widths):
            width = int(widths[s])  # the widest of the run: rows are sorted
            e = min(len(widths), s + max(1, step // (width * depth)))
            cols = torch.arange(width, device=self.device)
            j = j0[s:e, None] + cols
            cy = self._centre(j)
            owner = pose[s:e, None].expand(-1, width)
            z_hi, z_lo = ztop[owner], zbot[owner]
            if ua.shape[1]:
                z_hi = torch.minimum(z_hi, _lowest(ua[s:e], uc[s:e], cy))
            if da.shape[1]:
                z_lo = torch.maximum(z_lo, -_lowest(da[s:e], dc[s:e], cy))
            ok = (cols < ncol[s:e, None]) & (z_lo <= z_hi)
            self._mark(union, motion[owner], i[s:e, None].expand(-1, width), j, z_lo, z_hi, ok)
            s = e

    def _halfspaces(self, shape: _Shape, r, t) -> _Planes:
        """The half-spaces of P + B for many poses, sorted as ``push_halfspace`` sorts them."""
        torch = self.torch
        h, inf = self.h, torch.inf
        w = self._world(shape.verts, r, t)
        lo = [x.amin(1) for x in w]
        hi = [x.amax(1) for x in w]
        q = shape.faces
        n = [
            (r[:, 3 * a, None] * q[:, 0] + r[:, 3 * a + 1, None] * q[:, 1])
            + r[:, 3 * a + 2, None] * q[:, 2]
            for a in range(3)
        ]
        t0, t1, t2 = (t[:, a, None] for a in range(3))
        # 1. P's facets, widened by the cube's support h |n|_1
        off = (((q[:, 3] + n[0] * t0) + n[1] * t1) + n[2] * t2) + h * (
            (n[0].abs() + n[1].abs()) + n[2].abs()
        )
        mx, my, mz, offs, keep = [n[0]], [n[1]], [n[2]], [off], [torch.ones_like(off, dtype=bool)]
        # 2. the cube's faces at P's extent along x and y (vertical: mz = 0)
        one = torch.ones_like(lo[0])[:, None]
        zero = torch.zeros_like(one)
        for bx, by, value in ((1, 0, hi[0] + h), (-1, 0, -(lo[0] - h)),
                              (0, 1, hi[1] + h), (0, -1, -(lo[1] - h))):  # fmt: skip
            mx.append(one * bx if bx else zero)
            my.append(one * by if by else zero)
            mz.append(zero)
            offs.append(value[:, None])
            keep.append(torch.ones_like(zero, dtype=bool))
        # 3. silhouette edges along each axis, swept along that axis; the few edges whose two
        # facets face opposite ways along the axis are picked out first, per pose
        ea, eb, f1, f2 = shape.edges
        ids = torch.arange(len(ea), device=self.device).expand(len(r), -1)
        for ax in range(3):
            (edge,), real = _compact(torch, n[ax][:, f1] * n[ax][:, f2] < 0, (ids,), (0,))
            a = [x.gather(1, ea[edge]) for x in w]
            d = [x.gather(1, eb[edge]) - y for x, y in zip(w, a)]
            cone = [x.gather(1, f1[edge]) + x.gather(1, f2[edge]) for x in n]
            naught = torch.zeros_like(d[0])
            m = (
                [naught, d[2], -d[1]], [-d[2], naught, d[0]], [d[1], -d[0], naught]
            )[ax]  # fmt: skip  # m = d x e_ax
            # of +-m, the one inside the edge's normal cone, which is symmetric about n1 + n2
            flip = ((m[0] * cone[0] + m[1] * cone[1]) + m[2] * cone[2]) < 0
            m = [torch.where(flip, -x, x) for x in m]
            off = ((m[0] * a[0] + m[1] * a[1]) + m[2] * a[2]) + h * (
                (m[0].abs() + m[1].abs()) + m[2].abs()
            )
            mx.append(m[0])
            my.append(m[1])
            mz.append(m[2])
            offs.append(off)
            keep.append(real)
        del w, n
        mx, my, mz, offs, keep = (torch.cat(x, dim=1) for x in (mx, my, mz, offs, keep))
        # push_halfspace: bounds on z from above, from below, and vertical planes
        eps = 1e-12 * ((mx.abs() + my.abs()) + mz.abs())
        up = keep & (mz > eps)
        down = keep & ~up & (mz < -eps)
        flat = keep & ~up & ~down
        # padding that bounds nothing: A = +inf above, -inf below, B = C = 0
        (u_off, u_mx, u_my, u_mz), _ = _compact(torch, up, (offs, mx, my, mz), (inf, 0, 0, 1))
        (d_off, d_mx, d_my, d_mz), _ = _compact(torch, down, (offs, mx, my, mz), (-inf, 0, 0, 1))
        flat, _ = _compact(torch, flat, (offs, mx, my), (inf, 0, 0))
        return _Planes(
            lo=lo,
            hi=hi,
            up=(u_off / u_mz, u_mx / u_mz, u_my / u_mz),
            down=(d_off / d_mz, d_mx / d_mz, d_my / d_mz),
            flat=tuple(flat),
        )

    def _sphere(self, shape: _Shape, r, t, motion, union: _Union) -> None:
        """``raster_sphere`` for many poses of one sphere."""
        torch = self.torch
        h, rad = self.h, shape.radius
        r2 = rad * rad
        c = [t[:, a] for a in range(3)]
        ia, ib = self._first_cube(c[0] - rad - h), self._last_cube(c[0] + rad + h)
        ja, jb = self._first_cube(c[1] - rad - h), self._last_cube(c[1] + rad + h)
        nrow = (ib - ia + 1).clamp(min=0)
        ncol = (jb - ja + 1).clamp(min=0)
        step = max(1, int(_STEP_SHARE * self.memory) // 64)
        for s, e in _spans((nrow * ncol).cpu().numpy(), step):
            pose, offset = _expand(torch, nrow[s:e])
            pose = pose + s
            i = ia[pose] + offset
            dx = (self._centre(i) - c[0][pose]).abs() - h
            dx = torch.where(dx > 0, dx, 0.0)
            row, col = _expand(torch, ncol[pose])
            owner = pose[row]
            j = ja[owner] + col
            dy = (self._centre(j) - c[1][owner]).abs() - h
            dy = torch.where(dy > 0, dy, 0.0)
            d2 = dx[row] * dx[row] + dy * dy
            inside = ~(d2 > r2)
            root = torch.sqrt(torch.where(inside, r2 - d2, 0.0))
            cz = c[2][owner]
            self._mark(union, motion[owner], i[row], j, cz - root - h, cz + root + h, inside)

    def _mark(self, union: _Union, motion, i, j, z_lo, z_hi, ok) -> None:
        """``mark``: the runs [z_lo, z_hi] of columns (i, j), clipped to their motions' boxes."""
        torch = self.torch
        motion, i, j, z_lo, z_hi = (x[ok] for x in (motion, i, j, z_lo, z_hi))
        k0, k1 = self._first_cube(z_lo), self._last_cube(z_hi)
        low = union.k0[motion]
        k0 = torch.maximum(k0, low)
        k1 = torch.minimum(k1, low + union.nk[motion] - 1)
        ok = k1 >= k0
        union.add(motion[ok], i[ok], j[ok], k0[ok], k1[ok])


def _lowest(a, c, cy):
    """``lowest``: min over half-spaces k of a_k - c_k cy, for rows (T, K) and columns cy (T, W)."""
    import torch

    product = c[:, None, :] * cy[:, :, None]
    return torch.sub(a[:, None, :], product, out=product).amin(2)  # a - c cy, in place


def _finite(torch, x):
    """``x`` with infinities replaced by 0, so that it converts to an integer safely."""
    return torch.where(torch.isinf(x), 0.0, x)


def _compact(torch, mask, values, pads):
    """For each row, the entries of ``values`` where ``mask`` holds, padded to a common width.

    Returns:
        (compacted values, validity): the values (rows, width) in their original order, and
        which entries are real rather than padding.
    """
    rows = mask.shape[0]
    count = mask.sum(1)
    width = int(count.max()) if rows else 0
    index = torch.where(mask, torch.cumsum(mask, 1) - 1, width)  # the rest go to a spare column
    out = []
    for v, pad in zip(values, pads):
        full = torch.full((rows, width + 1), pad, dtype=v.dtype, device=v.device)
        full.scatter_(1, index, v)
        out.append(full[:, :width])
    valid = torch.arange(width, device=mask.device) < count[:, None]
    return out, valid


def _expand(torch, counts):
    """Ragged ranges: for counts c, the owner of each of sum(c) items and its offset in 0..c-1."""
    total = int(counts.sum())
    owner = torch.repeat_interleave(
        torch.arange(len(counts), device=counts.device), counts, output_size=total
    )
    start = torch.cumsum(counts, 0) - counts
    return owner, torch.arange(total, device=counts.device) - start[owner]


def _spans(weights: np.ndarray, limit: int) -> Iterator[tuple[int, int]]:
    """Consecutive spans of items whose weights sum to at most ``limit`` (at least one item)."""
    total = np.cumsum(weights)
    start = 0
    while start < len(weights):
        base = total[start - 1] if start else 0
        end = max(start + 1, int(np.searchsorted(total, base + limit, side="right")))
        yield start, end
        start = end
