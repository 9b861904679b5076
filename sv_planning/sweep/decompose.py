"""Convex decomposition of a non-convex mesh, for the labeler's parts.

The labeler's kernel rasterises convex parts exactly; a non-convex mesh labeled as its
convex hull fills its concavities (the UR5's forearm hull is 55 % larger than the mesh).
With a :class:`Decomposition` the mesh is split into convex pieces by CoACD (Wei et al.,
SIGGRAPH 2022; ``pip install 'sv-planning[mesh]'``), and then:

**Never less than the surface.** CoACD remeshes its input and returns the hulls of pieces
of that remeshed mesh, which need not contain every original triangle.
:func:`cover_surface` assigns each original triangle to the part it lies in (or, where it
lies in none, the part it stands least outside of) and makes each part the hull of CoACD's
part together with the vertices of its triangles. A triangle is the hull of its vertices,
so every triangle lies in a part, and every cube a triangle touches is labeled whatever
CoACD returned: the guarantee holds by construction, and it is re-established every time
a decomposition is used, cached or not. Each part is then clipped to the mesh's hull, the
triangles' vertices kept exactly, so the parts label no cube that the hull does not.

**Cached by content.** CoACD takes seconds to a minute per mesh, so its output is stored
under ``$XDG_CACHE_HOME/sv-planning/decompositions/`` (``~/.cache`` by default), named by
the SHA-256 of the mesh's vertices and triangles as loaded, the settings and the CoACD
version. Entries are ``.npz`` files written atomically and read with
``allow_pickle=False``; an entry that does not read back as a valid decomposition of that
key is refused (with a warning) and computed again.

Only a mesh that is not convex is split: one with a vertex or a triangle's centroid more
than ``min_depth`` (0.2 % of its bounding box's diagonal) inside its hull
(:func:`concavity`). This does not rely on the mesh's volume, which an open or
inconsistently oriented mesh (most of OMPL.app's robots) does not have; the Panda's convex
meshes measure at most 0.07 % and keep their hull, so their labels do not change.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np
from scipy.spatial import ConvexHull, HalfspaceIntersection

from .._warn import warn
from ..errors import LabelerSettingsError, SVPlanningError

#: The CoACD release this package is tested with (the ``mesh`` extra pins it).
COACD_VERSION = "1.0.14"

#: Bumped when the cached file's layout or meaning changes.
CACHE_FORMAT = "sv-planning-decomposition/1"


class DecompositionError(SVPlanningError):
    """A decomposition that cannot be made: CoACD missing, or not the version asked for."""


@dataclass(frozen=True)
class Decomposition:
    """How non-convex meshes are split into convex parts (CoACD's parameters).

    Attributes:
        threshold: CoACD's concavity threshold, relative to the mesh's size (its default,
            0.05): lower gives more, tighter parts.
        max_convex_hull: at most this many parts (-1: no limit).
        preprocess_resolution: CoACD's manifold remeshing resolution (its default, 50).
        resolution: CoACD's sampling resolution for the concavity (its default, 2000).
        mcts_nodes, mcts_iterations, mcts_max_depth: CoACD's tree search (its defaults).
        max_part_vertices: CoACD decimates each part's hull to at most this many vertices
            (0: no decimation). The kernel's cost per pose grows with a part's facets, and
            CoACD's undecimated parts of a remeshed curved surface have hundreds (labels
            up to 13 times slower than the hull's); :func:`cover_surface` gives the
            surface back whatever the decimation took.
        seed: CoACD's random seed: with the rest, the parts are a function of the mesh.
        min_depth: split only meshes whose :func:`concavity` exceeds this share of their
            bounding box's diagonal (0.002); others keep their hull.
        library: the decomposer and its version; another version's parts may differ, so
            a decomposition asked with one version is refused by another.
    """

    threshold: float = 0.05
    max_convex_hull: int = -1
    preprocess_resolution: int = 50
    resolution: int = 2000
    mcts_nodes: int = 20
    mcts_iterations: int = 150
    mcts_max_depth: int = 3
    max_part_vertices: int = 32
    seed: int = 0
    min_depth: float = 0.002
    library: str = f"coacd=={COACD_VERSION}"

    def __post_init__(self) -> None:
        if not (isinstance(self.threshold, (int, float)) and 0 < self.threshold <= 1):
            raise LabelerSettingsError(
                f"decomposition threshold must be in (0, 1], got {self.threshold!r}"
            )
        for name in ("preprocess_resolution", "resolution", "mcts_nodes", "mcts_iterations",
                     "mcts_max_depth"):  # fmt: skip
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise LabelerSettingsError(
                    f"decomposition {name} must be an integer >= 1, got {value!r}"
                )
        mpv = self.max_part_vertices
        integer = isinstance(mpv, (int, np.integer)) and not isinstance(mpv, bool)
        if not integer or mpv < 0 or 0 < mpv < 4:
            raise LabelerSettingsError(
                f"decomposition max_part_vertices must be 0 (no decimation) or >= 4, got {mpv!r}"
            )
        mch = self.max_convex_hull
        if isinstance(mch, bool) or not isinstance(mch, (int, np.integer)) or mch == 0 or mch < -1:
            raise LabelerSettingsError(
                f"decomposition max_convex_hull must be -1 (no limit) or >= 1, got {mch!r}"
            )
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)):
            raise LabelerSettingsError(f"decomposition seed must be an integer, got {self.seed!r}")
        if not (isinstance(self.min_depth, (int, float)) and self.min_depth >= 0):
            raise LabelerSettingsError(
                f"decomposition min_depth must be a number >= 0, got {self.min_depth!r}"
            )
        if not (isinstance(self.library, str) and self.library.startswith("coacd==")):
            raise LabelerSettingsError(
                f"decomposition library must be 'coacd==VERSION', got {self.library!r}"
            )

    def to_dict(self) -> dict:
        """Plain JSON data; ``Decomposition(**d)`` reads it back."""
        return asdict(self)

    @classmethod
    def of(cls, value) -> Decomposition | None:
        """The decomposition ``value`` asks for.

        None or False (none), True (the defaults), a :class:`Decomposition`, or its
        ``to_dict()`` data.
        """
        if value is None or value is False:
            return None
        if value is True:
            return cls()
        if isinstance(value, cls):
            return value
        if isinstance(value, dict):
            unknown = set(value) - {f.name for f in fields(cls)}
            if unknown:
                raise LabelerSettingsError(
                    f"decompose has unknown settings {sorted(unknown)}; "
                    f"known: {[f.name for f in fields(cls)]}"
                )
            return cls(**value)
        raise LabelerSettingsError(
            f"decompose must be None, True, a Decomposition or its dict, got {value!r}"
        )


# ---- the mesh ------------------------------------------------------------------------------


def mesh_arrays(mesh) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (V, 3) float64 and triangles (T, 3) int64 of a Coal ``BVHModel``."""
    vertices = np.array(mesh.vertices(), dtype=np.float64).reshape(-1, 3)
    triangles = np.array(
        [[t[0], t[1], t[2]] for t in (mesh.tri_indices(i) for i in range(mesh.num_tris))],
        dtype=np.int64,
    ).reshape(-1, 3)
    return vertices, triangles


def concavity(vertices: np.ndarray, triangles: np.ndarray) -> float:
    """How deep (relative to the bounding box's diagonal) the mesh goes inside its hull.

    The largest distance below the hull's surface of a vertex or a triangle's centroid:
    0 for a convex mesh.
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    points = np.vstack([vertices, vertices[triangles].mean(axis=1)]) if len(triangles) else vertices
    try:
        eq = ConvexHull(vertices).equations
    except Exception:  # flat: no inside
        return 0.0
    height = np.full(len(points), -np.inf)  # the largest facet plane value: -depth inside
    for lo in range(0, len(eq), 256):
        e = eq[lo : lo + 256]
        height = np.maximum(height, (points @ e[:, :3].T + e[:, 3]).max(axis=1))
    diagonal = float(np.linalg.norm(np.ptp(vertices, axis=0)))
    return max(float(-height.min()), 0.0) / diagonal if diagonal > 0 else 0.0


def mesh_key(vertices: np.ndarray, triangles: np.ndarray, settings: Decomposition) -> str:
    """SHA-256 of the mesh's content, the settings and the cache format: the cache's name."""
    h = hashlib.sha256()
    h.update(CACHE_FORMAT.encode())
    h.update(json.dumps(settings.to_dict(), sort_keys=True).encode())
    h.update(np.ascontiguousarray(vertices, dtype="<f8").tobytes())
    h.update(np.ascontiguousarray(triangles, dtype="<i8").tobytes())
    return h.hexdigest()


def cache_dir() -> Path:
    """``$XDG_CACHE_HOME/sv-planning/decompositions`` (``~/.cache`` when unset)."""
    root = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(root) / "sv-planning" / "decompositions"


# ---- CoACD -----------------------------------------------------------------------------------


def _coacd():
    try:
        import coacd
    except ImportError as exc:
        raise DecompositionError(
            "decompose needs CoACD, which is not installed: pip install 'sv-planning[mesh]' "
            f"(or pip install coacd=={COACD_VERSION})"
        ) from exc
    return coacd


def run_coacd(vertices: np.ndarray, triangles: np.ndarray, settings: Decomposition) -> list:
    """CoACD's parts of the mesh, each an array of points (n, 3); not cached."""
    coacd = _coacd()
    from importlib.metadata import version

    have = f"coacd=={version('coacd')}"
    if have != settings.library:
        raise DecompositionError(
            f"the decomposition asks for {settings.library}, {have} is installed: install "
            f"that version, or ask for library={have!r} (its parts may differ)"
        )
    coacd.set_log_level("error")
    # Coal keeps a triangle soup when a mesh is built triangle by triangle: weld repeated
    # vertices so that CoACD sees the mesh's connectivity (a closed mesh is then manifold)
    welded, inverse = np.unique(np.asarray(vertices, np.float64), axis=0, return_inverse=True)
    tris = inverse.reshape(-1)[np.asarray(triangles, np.int64)]
    a, b, c = tris.T
    tris = tris[(a != b) & (b != c) & (a != c)]
    mesh = coacd.Mesh(welded, tris.astype(np.int32))
    parts = coacd.run_coacd(
        mesh,
        threshold=float(settings.threshold),
        max_convex_hull=int(settings.max_convex_hull),
        preprocess_mode="auto",
        preprocess_resolution=int(settings.preprocess_resolution),
        resolution=int(settings.resolution),
        mcts_nodes=int(settings.mcts_nodes),
        mcts_iterations=int(settings.mcts_iterations),
        mcts_max_depth=int(settings.mcts_max_depth),
        decimate=settings.max_part_vertices > 0,
        max_ch_vertex=int(settings.max_part_vertices or 256),
        seed=int(settings.seed),
    )
    return [np.asarray(v, dtype=np.float64).reshape(-1, 3) for v, _ in parts]


def _read_entry(path: Path, key: str) -> list | None:
    """The parts stored at ``path`` for ``key``; None when absent, refused when invalid."""
    if not path.exists():
        return None
    try:
        with np.load(path, allow_pickle=False) as z:
            stored = str(z["key"][()])
            points = np.asarray(z["points"], dtype=np.float64)
            offsets = np.asarray(z["offsets"])
        ok = (
            stored == key
            and points.ndim == 2
            and points.shape[1] == 3
            and np.isfinite(points).all()
            and offsets.ndim == 1
            and len(offsets) >= 2
            and offsets.dtype.kind in "iu"
            and offsets[0] == 0
            and offsets[-1] == len(points)
            and (np.diff(offsets) >= 1).all()
        )
    except Exception as exc:  # a truncated or foreign file: any read error refuses it
        ok, why = False, f"{type(exc).__name__}: {exc}"
    else:
        why = "not a decomposition of this mesh with these settings"
    if not ok:
        warn(f"refusing the corrupt decomposition cache entry {path} ({why}); computing it again")
        return None
    return [points[a:b] for a, b in zip(offsets[:-1], offsets[1:])]


def _write_entry(path: Path, key: str, parts: list) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    offsets = np.concatenate([[0], np.cumsum([len(p) for p in parts])]).astype(np.int64)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            np.savez(f, key=np.array(key), points=np.vstack(parts), offsets=offsets)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def coacd_parts(
    vertices: np.ndarray, triangles: np.ndarray, settings: Decomposition
) -> list:
    """CoACD's parts of the mesh, from the cache or computed (and then stored)."""
    key = mesh_key(vertices, triangles, settings)
    path = cache_dir() / f"{key}.npz"
    parts = _read_entry(path, key)
    if parts is None:
        parts = run_coacd(vertices, triangles, settings)
        if not parts:
            return []
        try:
            _write_entry(path, key, parts)
        except OSError as exc:  # a read-only home: label anyway, uncached
            warn(f"cannot write the decomposition cache {path}: {exc}")
    return parts


# ---- the surface guarantee -------------------------------------------------------------------


@dataclass(frozen=True)
class Cover:
    """Convex point sets whose hulls hold every triangle, and what it took."""

    parts: list  # point arrays (n, 3), each a part's hull's input
    missed: int  # triangles in no CoACD part (by more than rounding), given to the nearest
    grown: int  # parts that took such triangles
    worst: float  # how far (m) the worst missed triangle stood outside its part's hull


def cover_surface(parts: list, vertices: np.ndarray, triangles: np.ndarray) -> Cover:
    """Parts whose hulls contain every triangle of the mesh (see the module's docstring).

    Each triangle goes to the part whose hull it stands least outside of (the largest
    signed distance of its vertices to the hull's facet planes, ≤ 0 inside), and each
    part becomes the hull of its own points and its triangles' vertices. Flat or empty
    parts are dropped first (their triangles go elsewhere); with none left, the mesh's own
    vertices make one part, its hull.

    Then each part is clipped to the mesh's hull (CoACD's remeshing can stand outside
    it): the vertices of the intersection, with the part's triangles' vertices added
    exactly. So the parts never label a cube that the hull does not, and still hold every
    triangle.
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    triangles = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    used = np.unique(triangles)
    hulls, kept = [], []
    for p in parts:
        p = np.asarray(p, dtype=np.float64).reshape(-1, 3)
        try:
            hull = ConvexHull(p)
        except Exception:  # flat or too few points: no volume to rasterise
            continue
        hulls.append(hull.equations)
        kept.append(p[hull.vertices])
    if not kept or len(triangles) == 0:
        return Cover(parts=[vertices[used] if len(used) else vertices], missed=0, grown=0,
                     worst=0.0)  # fmt: skip
    # signed distance of each used vertex outside each part (max over its facet planes)
    outside = np.empty((len(kept), len(vertices)))
    x = vertices[used]
    for k, eq in enumerate(hulls):
        d = np.full(len(x), -np.inf)
        for lo in range(0, len(eq), 256):  # bounded memory for hulls of many facets
            e = eq[lo : lo + 256]
            d = np.maximum(d, (x @ e[:, :3].T + e[:, 3]).max(axis=1))
        outside[k, used] = d
    per_tri = outside[:, triangles].max(axis=2)  # (parts, T)
    best = per_tri.argmin(axis=0)
    gap = per_tri[best, np.arange(len(triangles))]
    scale = float(np.abs(vertices[used]).max()) + 1.0
    missed = gap > 1e-9 * scale
    out = []
    grown = 0
    try:
        whole = ConvexHull(vertices[used]).equations
    except Exception:  # a flat mesh: nothing to clip to
        whole = None
    for k, p in enumerate(kept):
        mine = vertices[np.unique(triangles[best == k])]
        if missed[best == k].any():
            grown += 1
        part = np.vstack([p, mine]) if len(mine) else p
        if whole is not None:
            part = _clip(part, whole, mine)
        out.append(part)
    return Cover(
        parts=out,
        missed=int(missed.sum()),
        grown=grown,
        worst=float(max(gap.max(), 0.0)),
    )


def _clip(points: np.ndarray, planes: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """The vertices of hull(points) ∩ {planes}, and ``keep`` (points inside both) exactly.

    ``points`` themselves where the intersection has no interior to start from.
    """
    from scipy.optimize import linprog

    try:
        own = ConvexHull(points).equations
    except Exception:
        return points
    if (points @ planes[:, :3].T + planes[:, 3] <= 0).all():
        return points  # inside the hull already
    eq = np.vstack([own, planes])  # n·x + c <= 0, unit n
    # the centre of the largest ball inside both: an interior point for the intersection
    res = linprog(
        np.r_[0.0, 0.0, 0.0, -1.0],
        A_ub=np.hstack([eq[:, :3], np.ones((len(eq), 1))]),
        b_ub=-eq[:, 3],
        bounds=[(None, None)] * 3 + [(0, None)],
        method="highs",
    )
    scale = float(np.ptp(points, axis=0).max())
    if not res.success or res.x[3] <= 1e-9 * scale:
        return points
    try:
        corners = HalfspaceIntersection(eq, res.x[:3]).intersections
    except Exception:  # qhull's precision: keep the unclipped part, which is safe
        return points
    return np.vstack([corners, keep]) if len(keep) else corners


def decompose_mesh(mesh, settings: Decomposition) -> Cover | None:
    """A Coal mesh's convex parts (cached CoACD, then :func:`cover_surface`).

    None for a mesh whose :func:`concavity` is at most ``settings.min_depth``: its hull.
    """
    vertices, triangles = mesh_arrays(mesh)
    if concavity(vertices, triangles) <= settings.min_depth:
        return None
    return cover_surface(coacd_parts(vertices, triangles, settings), vertices, triangles)
