"""Plan for the L-shaped body through a window, Euclidean against SV′ nearest neighbours.

python examples/plan_lshape_window.py [--model CHECKPOINT] [--time 10]
"""

import argparse

from ompl import util as ou

from sv_planning import load_robot
from sv_planning.learn import SVModel, load_pretrained
from sv_planning.planning import (
    EuclideanDistance,
    SVDistance,
    generate_problem,
    make_setup,
    path_sv,
    register_metric,
)

parser = argparse.ArgumentParser()
parser.add_argument("--model", help="checkpoint folder (default: the pretrained lshape model)")
parser.add_argument("--time", type=float, default=10.0)
args = parser.parse_args()

ou.RNG.setSeed(1)
robot = load_robot("lshape")
model = SVModel.load(args.model, robot) if args.model else load_pretrained(robot)
problem = generate_problem(robot, "window", seed=0)
for metric in (EuclideanDistance(robot), SVDistance(model, robot)):
    ss = make_setup(robot, problem)
    planner = register_metric(ss, metric, planner="rrtconnect", seed=0)
    status = ss.solve(args.time)
    path = ss.solution()
    print(
        f"{planner.getName():24} {status.asString():16} {len(path):3} waypoints, "
        f"SV' {path_sv(model, path):.4f} m³, {planner.counters['metric_calls']} metric calls"
    )
