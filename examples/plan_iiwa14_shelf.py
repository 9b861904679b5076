"""Plan for the iiwa14 in a built-in bookshelf problem the way docs/results.md recommends.

A motion validator that spaces its checks by how far the arm moves (no point more than
7 cm between checked states), the pretrained swept-volume embedding as the metric (or,
with ``--metric prefilter`` or a network of your own, ``--model``, the prefiltered SV′ of
that network: the small one-order ``fast1`` unless given), and the RRT-Connect that backs
off from a colliding step; then the same problem and sampler seed with Euclidean distance,
for comparison. A path's SV′ is the pairwise network's.

    python examples/plan_iiwa14_shelf.py [--metric embedding|prefilter] [--model CHECKPOINT]
        [--time 5] [--width 64] [--planner rrtconnectbackoff|rrt|lazyprmheaviest]
"""

import argparse

from ompl import util as ou

from sv_planning import load_robot
from sv_planning.learn import SVModel, load_pretrained
from sv_planning.planning import (
    EmbeddingDistance,
    EuclideanDistance,
    PrefilterDistance,
    generate_problem,
    make_setup,
    path_sv,
    register_metric,
)

parser = argparse.ArgumentParser()
parser.add_argument(
    "--metric",
    choices=["embedding", "prefilter"],
    help="the SV′ metric (default: embedding; prefilter with --model)",
)
parser.add_argument("--model", help="checkpoint folder (default: the pretrained iiwa14 fast1)")
parser.add_argument("--time", type=float, default=5.0)
parser.add_argument("--width", type=int, default=64, help="prefilter candidates per query")
parser.add_argument(
    "--planner",
    default="rrtconnectbackoff",
    choices=["rrtconnectbackoff", "rrt", "lazyprmheaviest"],
)
args = parser.parse_args()

ou.RNG.setSeed(1)
robot = load_robot("iiwa14")
model = SVModel.load(args.model, robot) if args.model else load_pretrained(robot, "fast1")
if (args.metric or ("prefilter" if args.model else "embedding")) == "embedding":
    sv_metric = EmbeddingDistance(load_pretrained(robot, "embed"), robot)
else:
    sv_metric = PrefilterDistance(model, width=args.width, robot=robot)
problem = generate_problem(robot, "bookshelf", seed=1)
for metric in (sv_metric, EuclideanDistance(robot)):
    ss = make_setup(robot, problem, workspace_resolution=0.07)
    planner = register_metric(ss, metric, args.planner, seed=0)
    status = ss.solve(args.time)
    c = planner.counters
    line = f"{planner.getName():36} {status.asString():20} {c['collision_checks']:7} checks"
    if ss.haveExactSolutionPath():
        path = ss.solution()
        line += f", {len(path)} waypoints, SV' {path_sv(model, path):.4f} m³"
    print(line + f", {c['metric_seconds']:.2f} s in the metric")
