"""See the Panda's swept volumes: one straight motion, and SV′ and Euclidean paths in a shelf.

Writes two pages that open offline in a browser (and, with --png, a picture of each, by
headless Chromium):

- ``panda_sweep.html``: the straight C-space motion from the problem's start to its goal,
  the arm at both ends and three poses between, and the cubes it sweeps as one surface;
- ``panda_shelf.html``: the shelf, the arm animated along the path that prefiltered SV′
  finds and along the one Euclidean distance finds (same problem, same sampler seed), and
  each path's swept volume.

    python examples/show_panda_shelf.py [--out DIR] [--time 5] [--seed 3] [--png]

Needs the viz extra: pip install 'sv-planning[viz]'.
"""

import argparse
from pathlib import Path

from ompl import util as ou

from sv_planning import load_robot
from sv_planning.learn import load_pretrained
from sv_planning.planning import (
    EuclideanDistance,
    PrefilterDistance,
    generate_problem,
    make_setup,
    register_metric,
)
from sv_planning.viz import path_page, save_html, save_png, sweep_page

parser = argparse.ArgumentParser()
parser.add_argument("--out", default=".", help="folder of the pages (default: here)")
parser.add_argument("--time", type=float, default=5.0, help="planning time per metric (s)")
parser.add_argument("--seed", type=int, default=3, help="which shelf problem (default: 3)")
parser.add_argument("--png", action="store_true", help="also write a PNG of each page")
args = parser.parse_args()

ou.RNG.setSeed(1)
ou.setLogLevel(ou.LOG_ERROR)
robot = load_robot("panda")
model = load_pretrained(robot, "fast1")
problem = generate_problem(robot, "shelf", seed=args.seed)
out = Path(args.out)
out.mkdir(parents=True, exist_ok=True)

pages = {"panda_sweep": sweep_page(robot, problem.start, problem.goal)}
paths = {}
for name, metric in (
    ("SV′", PrefilterDistance(model, robot=robot)),
    ("Euclidean", EuclideanDistance(robot)),
):
    ss = make_setup(robot, problem, workspace_resolution=0.07)
    register_metric(ss, metric, "rrtconnectbackoff", seed=0)
    status = ss.solve(args.time)
    print(f"{name:10} {status.asString()}: {len(ss.solution())} waypoints")
    if ss.haveSolutionPath():
        paths[name] = ss.solution()
if paths:
    pages["panda_shelf"] = path_page(robot, problem.scene, paths)

for name, page in pages.items():
    print(f"{name:10} {save_html(page, out / f'{name}.html')}: {page.title}")
    if args.png:
        print(f"{name:10} {save_png(page, out / f'{name}.png')}")
