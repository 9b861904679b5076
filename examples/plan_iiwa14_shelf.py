"""Plan for the iiwa14 in a built-in shelf scene with the prefiltered SV metric.

python examples/plan_iiwa14_shelf.py [--model CHECKPOINT] [--time 5] [--width 64]
"""

import argparse

from ompl import util as ou

from sv_planning import load_robot
from sv_planning.learn import SVModel, load_pretrained
from sv_planning.planning import (
    PrefilterDistance,
    generate_problem,
    make_setup,
    path_sv,
    register_metric,
)

parser = argparse.ArgumentParser()
parser.add_argument("--model", help="checkpoint folder (default: the pretrained iiwa14 model)")
parser.add_argument("--time", type=float, default=5.0)
parser.add_argument("--width", type=int, default=64)
args = parser.parse_args()

ou.RNG.setSeed(1)
robot = load_robot("iiwa14")
model = SVModel.load(args.model, robot) if args.model else load_pretrained(robot)
ss = make_setup(robot, generate_problem(robot, "shelf", seed=0))
planner = register_metric(ss, PrefilterDistance(model, width=args.width, robot=robot), "rrtconnect")
status = ss.solve(args.time)
path = ss.solution()
print(f"{status.asString()}: {len(path)} waypoints, SV' {path_sv(model, path):.4f} m³")
print(planner.counters)
