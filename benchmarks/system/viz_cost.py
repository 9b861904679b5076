"""What a page costs: seconds to build and write it, and its size, for each robot.

    python -m benchmarks.system.viz_cost [--robots lshape,iiwa14,panda] [--repeats 3] [--quiet]
        [--json]

Two pages per robot, as ``sv-planning sweep --html`` and ``plan --html --compare`` write
them:

- ``sweep``: a straight motion whose swept volume holds about 5 000 cubes at Δ = 0.025 m
  (a random motion, shortened by bisection until its cube count is within 2 % of 5 000),
  the arm at both ends and three poses between;
- ``path``: two 50-waypoint paths in the built-in shelf (the lshape: the window), each
  animated and drawn with its swept volume.

"page s" is building the page from the cubes and writing the file, best of ``--repeats``,
with the robot's visual meshes already loaded; "first s" is the first page of the process,
which loads them (the Panda's COLLADA meshes take most of it); "label s" is the labeler's
time for the cubes, which a page is given or computes. The budget is a page in under a
second and under 10 MB.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

import sv_planning as sv
from benchmarks.common import argument_parser, print_json
from sv_planning.benchmarking import machine
from sv_planning.planning import generate_problem
from sv_planning.viz import path_cells, path_page, save_html, sweep_page
from sv_planning.viz.drawing import _VISUALS

CUBES = 5000
WAYPOINTS = 50
RESOLUTION = 0.025


def motion_of(robot, labeler, cubes, rng):
    """A motion q1 -> q2 whose swept volume holds about ``cubes`` cubes."""
    for _ in range(50):
        q1, far = robot.sample_uniform(2, rng)
        if labeler.counts(q1, far)[0] < cubes:
            continue
        lo, hi = 0.0, 1.0
        for _ in range(30):
            t = (lo + hi) / 2
            n = labeler.counts(q1, q1 + t * (far - q1))[0]
            if abs(n - cubes) <= 0.02 * cubes:
                return q1, q1 + t * (far - q1)
            lo, hi = (t, hi) if n < cubes else (lo, t)
    raise RuntimeError(f"no motion of {robot.name} sweeps {cubes} cubes")


def path_of(robot, start, goal, rng, n=WAYPOINTS):
    """``n`` waypoints from start to goal, wandering a little inside the bounds."""
    t = np.linspace(0, 1, n)[:, None]
    wobble = np.sin(np.pi * t) * rng.uniform(-0.3, 0.3, size=(1, robot.dof))
    span = robot.upper - robot.lower
    q = (1 - t) * start + t * goal + wobble * span * 0.2
    return np.clip(q, robot.lower, robot.upper)


def timed(build, repeats):
    best = None
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as tmp:
            begin = time.perf_counter()
            page = build()
            path = save_html(page, Path(tmp) / "page.html")
            seconds = time.perf_counter() - begin
            size = path.stat().st_size
        best = seconds if best is None else min(best, seconds)
    return best, size, page


def measure(name, repeats, rng):
    robot = sv.load_robot(name)
    labeler = sv.SweptVolumeLabeler(robot, resolution=RESOLUTION)
    q1, q2 = motion_of(robot, labeler, CUBES, rng)
    begin = time.perf_counter()
    cells = labeler.cells(q1, q2)
    label = time.perf_counter() - begin
    _VISUALS.pop(robot, None)  # the first page loads the robot's meshes
    first, _, _ = timed(lambda: sweep_page(robot, q1, q2, cells, resolution=RESOLUTION), 1)
    warm, size, page = timed(
        lambda: sweep_page(robot, q1, q2, cells, resolution=RESOLUTION), repeats
    )
    rows = [
        {
            "robot": name,
            "page": "sweep",
            "cubes": int(len(cells)),
            "faces": page.info["faces"],
            "waypoints": 2,
            "label_s": label,
            "first_s": first,
            "page_s": warm,
            "mb": size / 1e6,
        }
    ]
    scene_name = "window" if name == "lshape" else "shelf"
    problem = generate_problem(robot, scene_name, seed=0)
    paths = {
        "SV′": path_of(robot, problem.start, problem.goal, rng),
        "Euclidean": path_of(robot, problem.start, problem.goal, rng),
    }
    begin = time.perf_counter()
    cells = {k: path_cells(labeler, q) for k, q in paths.items()}
    label = time.perf_counter() - begin
    warm, size, page = timed(
        lambda: path_page(robot, problem.scene, paths, cells=cells, resolution=RESOLUTION),
        repeats,
    )
    rows.append(
        {
            "robot": name,
            "page": "path",
            "cubes": int(sum(len(c) for c in cells.values())),
            "faces": int(sum(p["faces"] for p in page.info["paths"].values())),
            "waypoints": WAYPOINTS,
            "label_s": label,
            "first_s": None,
            "page_s": warm,
            "mb": size / 1e6,
        }
    )
    return rows


def main(argv=None):
    parser = argument_parser(__doc__)
    parser.add_argument("--robots", default="lshape,iiwa14,panda")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    names = args.robots.split(",")
    rows = []
    for name in tqdm(names, desc="viz_cost", unit="robot", disable=args.quiet):
        rows += measure(name, args.repeats, rng)
    print(f"machine: {machine()}")
    print(
        f"{'robot':8} {'page':6} {'cubes':>7} {'faces':>7} {'waypts':>6} {'label s':>8} "
        f"{'first s':>8} {'page s':>7} {'MB':>6}"
    )
    for r in rows:
        first = f"{r['first_s']:8.3f}" if r["first_s"] is not None else f"{'':8}"
        print(
            f"{r['robot']:8} {r['page']:6} {r['cubes']:7d} {r['faces']:7d} {r['waypoints']:6d} "
            f"{r['label_s']:8.3f} {first} {r['page_s']:7.3f} {r['mb']:6.2f}"
        )
    ok = all(r["page_s"] < 1.0 and r["mb"] < 10 for r in rows)
    print(f"budget (page < 1 s, < 10 MB): {'met' if ok else 'NOT met'}")
    print_json(args, {"machine": machine(), "rows": rows, "budget_met": ok})


if __name__ == "__main__":
    main()
