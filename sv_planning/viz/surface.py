"""The surface of a set of cubes: the faces between an occupied and an empty cube.

A swept volume of the labeler is a set of cubes ``(i, j, k)``, each
``[iΔ, (i+1)Δ) × [jΔ, (j+1)Δ) × [kΔ, (k+1)Δ)``. Drawn as one box per cube it would carry
six faces a cube, most of them hidden inside; its boundary is the faces whose neighbour
across the face is empty, and that is what a page draws, as one triangle mesh.
"""

from __future__ import annotations

import numpy as np

from ..errors import SVPlanningError

#: The six face directions, as (axis, sign): -x, +x, -y, +y, -z, +z.
DIRECTIONS = np.array(
    [[-1, 0, 0], [1, 0, 0], [0, -1, 0], [0, 1, 0], [0, 0, -1], [0, 0, 1]], dtype=np.int64
)


class CellsError(SVPlanningError, ValueError):
    """Cube indices that are not an (m, 3) array of integers."""


def check_cells(cells) -> np.ndarray:
    """``cells`` as a sorted, duplicate-free int64 array of shape (m, 3).

    Raises:
        CellsError: not an (m, 3) array of whole numbers.
    """
    try:
        arr = np.asarray(cells)
    except (TypeError, ValueError) as exc:
        raise CellsError(f"cells must be an (m, 3) array of cube indices, got {cells!r}") from exc
    if arr.size == 0:
        return np.zeros((0, 3), dtype=np.int64)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise CellsError(f"cells must have shape (m, 3) (cube indices i, j, k), got {arr.shape}")
    if arr.dtype.kind == "f":
        if not np.isfinite(arr).all() or (arr != np.round(arr)).any():
            raise CellsError("cells must be whole cube indices (i, j, k), got fractions or NaN")
    elif arr.dtype.kind not in "iu":
        raise CellsError(f"cells must be integers (cube indices), got dtype {arr.dtype}")
    arr = arr.astype(np.int64)
    lo = arr.min(axis=0)
    span = arr.max(axis=0) - lo + 1
    if float(span[0]) * float(span[1]) * float(span[2]) >= 2.0**56:
        raise CellsError(f"cells span {span.tolist()} cubes: too far apart to draw as one mesh")
    # one int64 key per cube, in lexicographic order: np.unique of the keys is far faster
    # than np.unique(axis=0), which sorts rows as structured records
    c = arr - lo
    keys = np.unique((c[:, 0] * span[1] + c[:, 1]) * span[2] + c[:, 2])
    out = np.empty((len(keys), 3), dtype=np.int64)
    out[:, 2] = keys % span[2]
    rest = keys // span[2]
    out[:, 1] = rest % span[1]
    out[:, 0] = rest // span[1]
    return out + lo


def _keys(cells: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One int64 key per cube and the key offsets of the six neighbours."""
    lo = cells.min(axis=0) - 1
    span = cells.max(axis=0) - lo + 2
    if float(span[0]) * float(span[1]) * float(span[2]) >= 2.0**56:
        raise CellsError(f"cells span {span.tolist()} cubes: too far apart to draw as one mesh")
    c = cells - lo
    keys = (c[:, 0] * span[1] + c[:, 1]) * span[2] + c[:, 2]
    offsets = (DIRECTIONS[:, 0] * span[1] + DIRECTIONS[:, 1]) * span[2] + DIRECTIONS[:, 2]
    return keys, offsets


def boundary_faces(cells) -> tuple[np.ndarray, np.ndarray]:
    """The faces of a cube set that separate an occupied cube from an empty one.

    Args:
        cells: cube indices (m, 3); repeats are counted once.

    Returns:
        ``(cube, direction)``: for each boundary face, the row of its occupied cube in the
        sorted, duplicate-free cells (F,), and its direction (F,), an index into
        :data:`DIRECTIONS` (0: -x, 1: +x, 2: -y, 3: +y, 4: -z, 5: +z).

    Raises:
        CellsError: ``cells`` is not an (m, 3) array of integers.
    """
    return _boundary(check_cells(cells))


def _boundary(cells: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    if len(cells) == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    keys, offsets = _keys(cells)  # sorted, as the cells are (lexicographic order)
    neighbours = keys[:, None] + offsets[None, :]  # (m, 6)
    at = np.searchsorted(keys, neighbours).clip(max=len(keys) - 1)
    empty = keys[at] != neighbours
    cube, direction = np.nonzero(empty)
    return cube.astype(np.int64), direction.astype(np.int64)


def cube_surface(cells, resolution: float) -> tuple[np.ndarray, np.ndarray]:
    """The boundary of a cube set as a triangle mesh, two triangles per boundary face.

    Corners are shared between the faces of one direction only, so that a viewer that
    averages normals over a vertex still shades each face flat.

    Args:
        cells: cube indices (m, 3).
        resolution: Δ, the cube side in metres.

    Returns:
        ``(vertices, triangles)``: float64 (V, 3) in metres and int64 (2F, 3), each
        triangle counter-clockwise seen from outside the volume.

    Raises:
        CellsError: bad ``cells`` or a resolution that is not a positive length.
    """
    if not (isinstance(resolution, (int, float, np.floating)) and np.isfinite(resolution)):
        raise CellsError(f"resolution must be a positive length in metres, got {resolution!r}")
    if resolution <= 0:
        raise CellsError(f"resolution must be a positive length in metres, got {resolution!r}")
    cells = check_cells(cells)
    cube, direction = _boundary(cells)
    if len(cube) == 0:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    axis = direction // 2
    positive = direction % 2 == 1
    eye = np.eye(3, dtype=np.int64)
    u = eye[(axis + 1) % 3]  # (F, 3): u × v = +axis
    v = eye[(axis + 2) % 3]
    base = cells[cube] + eye[axis] * positive[:, None]
    corners = np.stack([base, base + u, base + u + v, base + v], axis=1)  # (F, 4, 3)
    # seen from -axis, the same corners run the other way round
    corners[~positive] = corners[~positive][:, ::-1]
    # one vertex per (corner, direction): faces of one direction share their corners
    flat = corners.reshape(-1, 3)
    lo = flat.min(axis=0)
    span = flat.max(axis=0) - lo + 1
    c = flat - lo
    keys = ((c[:, 0] * span[1] + c[:, 1]) * span[2] + c[:, 2]) * 6 + np.repeat(direction, 4)
    unique, index = np.unique(keys, return_inverse=True)
    corner = unique // 6
    vertices = np.empty((len(unique), 3), dtype=np.int64)
    vertices[:, 2] = corner % span[2]
    vertices[:, 1] = (corner // span[2]) % span[1]
    vertices[:, 0] = corner // span[2] // span[1]
    index = index.reshape(-1, 4)
    triangles = np.concatenate([index[:, [0, 1, 2]], index[:, [0, 2, 3]]], axis=0)
    return (vertices + lo) * float(resolution), triangles.astype(np.int64)
