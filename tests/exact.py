"""Independent occupancy references for the tests: brute force over every cube.

Nothing here shares code with the labeler's kernel: boxes use the 15-axis separating
axis test, spheres the clamped point-box distance, and other shapes Coal's own
shape-shape collision test.
"""

from __future__ import annotations

import coal
import numpy as np


def candidate_centres(lo, hi, delta):
    """Centres of all cubes meeting the axis-aligned box [lo, hi], as (m, 3) with indices."""
    i0 = np.floor(np.asarray(lo) / delta).astype(int) - 1
    i1 = np.floor(np.asarray(hi) / delta).astype(int) + 1
    grids = np.meshgrid(*[np.arange(a, b + 1) for a, b in zip(i0, i1)], indexing="ij")
    idx = np.stack([g.ravel() for g in grids], axis=1)
    return idx, (idx + 0.5) * delta


def box_cells(rotation, translation, half, delta):
    """Cubes intersecting an oriented box, by the separating axis theorem."""
    R = np.asarray(rotation)
    t = np.asarray(translation)
    e = np.asarray(half)
    reach = np.abs(R) @ e
    idx, c = candidate_centres(t - reach, t + reach, delta)
    h = delta / 2
    axes = [R[:, i] for i in range(3)] + [np.eye(3)[j] for j in range(3)]
    axes += [np.cross(R[:, i], np.eye(3)[j]) for i in range(3) for j in range(3)]
    inside = np.ones(len(c), dtype=bool)
    d = c - t
    for L in axes:
        if np.linalg.norm(L) < 1e-12:
            continue
        r_box = np.sum(e * np.abs(L @ R))
        r_cube = h * np.abs(L).sum()
        inside &= np.abs(d @ L) <= r_box + r_cube
    return {tuple(x) for x in idx[inside]}


def sphere_cells(centre, radius, delta):
    """Cubes within ``radius`` of ``centre`` (closest point of each cube)."""
    centre = np.asarray(centre)
    idx, c = candidate_centres(centre - radius, centre + radius, delta)
    h = delta / 2
    gap = np.maximum(np.abs(c - centre) - h, 0.0)
    return {tuple(x) for x in idx[(gap**2).sum(axis=1) <= radius**2]}


def coal_cells(shape, rotation, translation, delta, reach):
    """Cubes a Coal shape collides with, by Coal's own narrow phase, one cube at a time."""
    t = np.asarray(translation)
    idx, c = candidate_centres(t - reach, t + reach, delta)
    cube = coal.Box(delta, delta, delta)
    tf_shape = coal.Transform3s(np.asarray(rotation, dtype=float), t.astype(float))
    out = set()
    req = coal.CollisionRequest()
    for ijk, centre in zip(idx, c):
        res = coal.CollisionResult()
        if coal.collide(shape, tf_shape, cube, coal.Transform3s(np.eye(3), centre), req, res):
            out.add(tuple(ijk))
    return out
