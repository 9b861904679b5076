"""Plan for the Panda in a built-in table scene with SVDistance registered in a SimpleSetup.

    python examples/plan_panda_table.py [--model CHECKPOINT] [--time 5]

Uses the pretrained Panda model (models/panda/default) unless --model is given.
"""

import argparse

from ompl import util as ou

from sv_planning import load_robot
from sv_planning.learn import SVModel, load_pretrained
from sv_planning.planning import SVDistance, generate_problem, make_setup, path_sv, register_metric

parser = argparse.ArgumentParser()
parser.add_argument("--model", help="checkpoint folder (default: the pretrained Panda model)")
parser.add_argument("--time", type=float, default=5.0)
args = parser.parse_args()

ou.RNG.setSeed(1)
robot = load_robot("panda")
model = SVModel.load(args.model, robot) if args.model else load_pretrained(robot)
ss = make_setup(robot, generate_problem(robot, "table", seed=0))
planner = register_metric(ss, SVDistance(model, robot), planner="prm")
status = ss.solve(args.time)
path = ss.solution()
print(f"{status.asString()}: {len(path)} waypoints, SV' {path_sv(model, path):.4f} m³")
print(planner.counters)
