"""Non-convex meshes as convex parts (CoACD) against their hull: parts, time, cubes, speed.

    python -m benchmarks.labeling.decomposition --omplapp DIR --urdf FILE [--package-dir D]
        [--mesh FILE ...] [--cells 40] [--poses 3] [--pairs 20] [--json]

For each OMPL.app robot (``DIR/*_robot.dae``), each mesh file of ``--mesh`` and each mesh
of each URDF's collision model (one row per distinct mesh), the mesh is a free rigid body
labeled at ``--poses`` random poses on a grid of Δ = (the mesh's longest side) /
``--cells``, once as its convex hull and once as the convex parts of ``decompose=True``
(fresh cache: the time is CoACD's and the surface cover's). Columns:

* parts, and how many triangles lay in no CoACD part (CoACD remeshes) and were given to
  the nearest part; the farthest such triangle's distance outside, in Δ;
* surface: whether every cube that a triangle touches (an exact triangle-box separating-
  axis test) is labeled, at every pose;
* the cubes labeled beyond the *solid*, the surface's cubes and the cubes they enclose: the
  filled voxelization (cubes not 6-connected to the outside through non-surface cubes).
  This holds for any mesh, open, inconsistently oriented or a triangle soup, where a
  winding number or ray parity would not; for a mesh with holes wider than Δ its interior
  leaks and counts as beyond;
* label time: ms per motion, ``--pairs`` random motions (positions within the mesh's
  diagonal, any rotation) of N = 100 steps, C kernel, parts against hull.

For each URDF a last row labels the whole arm at Δ = 0.025 m, N = 100, ``--pairs`` uniform
motions: time with parts against the hull, and the mean cubes labeled.
"""

from __future__ import annotations

import glob
import os
import tempfile
import time
import warnings
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
from scipy import ndimage

import sv_planning as sv
from benchmarks.common import argument_parser, print_json
from sv_planning.robots.lshape import rigid_body
from sv_planning.sweep.decompose import Decomposition, concavity, decompose_mesh, mesh_arrays


def surface_cubes(world: np.ndarray, triangles: np.ndarray, d: float) -> np.ndarray:
    """Cubes (m, 3) that the triangles (vertices ``world``) touch: exact SAT per candidate."""
    tri = world[triangles]  # (T, 3, 3)
    lo = np.floor(tri.min(axis=1) / d).astype(np.int64)
    hi = np.floor(tri.max(axis=1) / d).astype(np.int64)
    n = hi - lo + 1
    count = n.prod(axis=1)
    out = []
    order = np.argsort(count)
    for chunk in np.array_split(order, max(1, int(count.sum() // 2_000_000) + 1)):
        t = np.repeat(chunk, count[chunk])
        start = np.repeat(np.cumsum(count[chunk]) - count[chunk], count[chunk])
        r = np.arange(len(t)) - start
        nt = n[t]
        idx = lo[t] + np.stack([r // (nt[:, 1] * nt[:, 2]), (r // nt[:, 2]) % nt[:, 1],
                                r % nt[:, 2]], axis=1)  # fmt: skip
        out.append(idx[_overlap(tri[t], (idx + 0.5) * d, d / 2)])
    return np.unique(np.vstack(out), axis=0) if out else np.zeros((0, 3), np.int64)


def _overlap(tri: np.ndarray, centre: np.ndarray, h: float) -> np.ndarray:
    """Akenine-Möller's triangle-box test, (n, 3, 3) triangles against (n, 3) cube centres."""
    v = tri - centre[:, None, :]
    e = np.stack([v[:, 1] - v[:, 0], v[:, 2] - v[:, 1], v[:, 0] - v[:, 2]], axis=1)
    ok = np.ones(len(v), dtype=bool)
    axes = [np.broadcast_to(np.eye(3)[i], (len(v), 3)) for i in range(3)]
    axes.append(np.cross(e[:, 0], e[:, 1]))
    axes += [np.cross(np.eye(3)[i][None, :], e[:, j]) for i in range(3) for j in range(3)]
    for a in axes:
        p = np.einsum("nkj,nj->nk", v, a)
        r = h * np.abs(a).sum(axis=1)
        ok &= ~((p.min(axis=1) > r) | (p.max(axis=1) < -r))
    return ok


def solid(surface: np.ndarray) -> set:
    """The surface's cubes and those they enclose (the filled voxelization)."""
    lo = surface.min(axis=0) - 1
    shape = surface.max(axis=0) - lo + 2
    grid = np.zeros(shape, dtype=bool)
    grid[tuple((surface - lo).T)] = True
    filled = ndimage.binary_fill_holes(grid)  # 6-connected background
    return set(map(tuple, np.argwhere(filled) + lo))


def mesh_row(name, mesh, args, rng) -> dict:
    vertices, triangles = mesh_arrays(mesh)
    extent = float(np.ptp(vertices, axis=0).max())
    d = extent / args.cells
    body = rigid_body(name, [(name, mesh, pin.SE3.Identity())], position_bound=1e6)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        hull = sv.SweptVolumeLabeler(body, resolution=d, steps=100)
    start = time.perf_counter()
    settings = Decomposition(threshold=args.threshold)
    cover = decompose_mesh(mesh, settings)
    seconds = time.perf_counter() - start
    row = {
        "name": name,
        "triangles": len(triangles),
        "concavity": concavity(vertices, triangles),
        # None for an open mesh, which encloses no volume to compare the hull with
        "hull_excess_volume": _finite_or_none(hull.parts.hull_excess.get(name)),
        "resolution": d,
        "split": cover is not None,
    }
    if cover is None:
        return row
    parts = sv.SweptVolumeLabeler(body, resolution=d, steps=100, decompose=settings)
    row.update(parts=len(parts.parts), seconds=seconds, missed_triangles=cover.missed,
               grown_parts=cover.grown, worst_outside=cover.worst / d)  # fmt: skip
    covered, n_solid, n_hull, n_parts, hull_out, parts_out, parts_short = True, 0, 0, 0, 0, 0, 0
    centre = vertices.mean(axis=0)
    for _ in range(args.poses):
        q = np.zeros(6)
        q[3:] = rng.uniform(-np.pi, np.pi, 3)
        place = hull.part_placements(q[None])[0, 0]
        rot = place[:9].reshape(3, 3)
        q[:3] = -(rot @ centre) + rng.uniform(-d, d, 3)  # near the origin, off the grid
        place = hull.part_placements(q[None])[0, 0]
        world = vertices @ place[:9].reshape(3, 3).T + place[9:]
        surface = surface_cubes(world, triangles, d)
        ref = solid(surface)
        h = set(map(tuple, hull.cells(q)))
        p = set(map(tuple, parts.cells(q)))
        covered &= set(map(tuple, surface)) <= p
        n_solid += len(ref)
        n_hull += len(h)
        n_parts += len(p)
        hull_out += len(h - ref)
        parts_out += len(p - ref)
        parts_short += len(ref - p)
    row.update(surface_labeled=bool(covered), solid_cubes=n_solid, hull_cubes=n_hull,
               parts_cubes=n_parts, hull_beyond=hull_out / n_solid,
               parts_beyond=parts_out / n_solid,
               parts_short_of_solid=parts_short / n_solid)  # fmt: skip
    q1, q2 = (np.zeros((args.pairs, 6)) for _ in range(2))
    diag = float(np.linalg.norm(np.ptp(vertices, axis=0)))
    for q in (q1, q2):
        q[:, :3] = rng.uniform(-diag, diag, (args.pairs, 3))
        q[:, 3:] = rng.uniform(-np.pi, np.pi, (args.pairs, 3))
    row["hull_ms"] = _time(hull, q1, q2)
    row["parts_ms"] = _time(parts, q1, q2)
    return row


def _time(labeler, q1, q2) -> float:
    labeler.counts(q1[:1], q2[:1])
    start = time.perf_counter()
    labeler.counts(q1, q2)
    return 1e3 * (time.perf_counter() - start) / len(q1)


def arm_row(path, package_dirs, args, rng) -> dict:
    robot = sv.load_robot(path, package_dirs=package_dirs)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        hull = sv.SweptVolumeLabeler(robot, resolution=0.025, steps=100)
    settings = Decomposition(threshold=args.threshold)
    parts = sv.SweptVolumeLabeler(robot, resolution=0.025, steps=100, decompose=settings)
    q1, q2 = robot.sample_uniform(args.pairs, rng), robot.sample_uniform(args.pairs, rng)
    return {
        "name": f"{robot.name} (whole arm, Δ = 0.025 m)",
        "parts": len(parts.parts),
        "hull_parts": len(hull.parts),
        "hull_ms": _time(hull, q1, q2),
        "parts_ms": _time(parts, q1, q2),
        "hull_mean_cubes": float(hull.counts(q1, q2).mean()),
        "parts_mean_cubes": float(parts.counts(q1, q2).mean()),
    }


def main():
    parser = argument_parser(__doc__, quick="two OMPL.app robots, one pose, five motions")
    parser.add_argument("--omplapp", help="OMPL.app's resources/3D folder")
    parser.add_argument("--urdf", action="append", default=[], help="a URDF (repeatable)")
    parser.add_argument("--package-dir", action="append", default=[])
    parser.add_argument("--mesh", action="append", default=[], help="a mesh file (repeatable)")
    parser.add_argument("--no-arm", action="store_true", help="no whole-arm row for a URDF")
    parser.add_argument("--cells", type=int, default=40, help="cubes along a mesh's longest side")
    parser.add_argument("--poses", type=int, default=3)
    parser.add_argument("--pairs", type=int, default=20)
    parser.add_argument("--threshold", type=float, default=0.05, help="CoACD's concavity")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    if args.quick:
        args.poses, args.pairs = 1, 5
    os.environ["XDG_CACHE_HOME"] = tempfile.mkdtemp(prefix="sv-decomp-")  # CoACD's real time
    rng = np.random.default_rng(args.seed)
    meshes = []
    if args.omplapp:
        paths = sorted(glob.glob(os.path.join(args.omplapp, "*_robot.dae")))
        if args.quick:
            paths = [p for p in paths if Path(p).stem in ("Abstract_robot", "cubicles_robot")]
        meshes += [(Path(p).stem, coal.MeshLoader().load(p)) for p in paths]
    meshes += [(Path(p).stem, coal.MeshLoader().load(p)) for p in args.mesh]
    for urdf in args.urdf:
        robot = sv.load_robot(urdf, package_dirs=args.package_dir)
        seen = {}
        for obj in robot.collision_model.geometryObjects:
            if isinstance(obj.geometry, coal.BVHModelBase):
                v, t = mesh_arrays(obj.geometry)
                key = (v.tobytes(), t.tobytes())
                if key not in seen:
                    seen[key] = obj.name
                    meshes.append((obj.name, obj.geometry))
    rows = []
    for name, mesh in meshes:
        rows.append(mesh_row(name, mesh, args, rng))
        print(_line(rows[-1]), flush=True)
    arms = [] if args.no_arm else [arm_row(u, args.package_dir, args, rng) for u in args.urdf]
    print()
    print("| mesh | triangles | parts | CoACD s | triangles in no CoACD part | surface cubes "
          "labeled | beyond the solid: hull | parts | label ms: hull | parts |")
    print("|---" * 10 + "|")
    for r in rows:
        print(_line(r))
    for a in arms:
        print(f"| {a['name']} | | {a['parts']} (hull: {a['hull_parts']}) | | | | "
              f"{a['hull_mean_cubes']:.0f} cubes | {a['parts_mean_cubes']:.0f} cubes | "
              f"{a['hull_ms']:.1f} | {a['parts_ms']:.1f} |")
    print_json(args, {"cells": args.cells, "poses": args.poses, "pairs": args.pairs,
                      "threshold": args.threshold, "meshes": rows, "arms": arms})  # fmt: skip


def _line(r: dict) -> str:
    if not r["split"]:
        return (f"| {r['name']} | {r['triangles']} | convex (concavity {r['concavity']:.4f}): "
                "its hull, unchanged | | | | | | | |")  # fmt: skip
    return (
        f"| {r['name']} | {r['triangles']} | {r['parts']} | {r['seconds']:.1f} | "
        f"{r['missed_triangles']} (≤ {r['worst_outside']:.2f} Δ) | "
        f"{'yes' if r['surface_labeled'] else 'NO'} | {100 * r['hull_beyond']:.0f} % | "
        f"{100 * r['parts_beyond']:.0f} % | {r['hull_ms']:.2f} | {r['parts_ms']:.2f} |"
    )


def _finite_or_none(value):
    return None if value is None or value != value else value


if __name__ == "__main__":
    main()
