"""OMPL glue: setups and scenes for a Robot, metrics, metric-pluggable planners, SV objective.

Typical use::

    from sv_planning import load_robot
    from sv_planning.learn import load_pretrained
    from sv_planning.planning import SVDistance, generate_problem, make_setup, register_metric

    robot = load_robot("panda")
    ss = make_setup(robot, generate_problem(robot, "table", seed=0))
    register_metric(ss, SVDistance(load_pretrained("panda")), planner="rrtconnect")
    ss.solve(5.0)
    waypoints = ss.solution()
"""

from .broadphase import BroadPhase
from .collision import CollisionChecker
from .embedding import EmbeddingCache, EmbeddingDistance, EmbeddingIndex
from .factories import make_metric, make_planner, register_metric
from .generators import available_scenes, generate_problem, generate_scene
from .graph import Roadmap, Tree
from .lazy_prm import LazyPRM, LazyPRMOptions
from .metric import EuclideanDistance, Metric, SVDistance, path_sv
from .motion import CSpaceMotionValidator, DisplacementBound, WorkspaceMotionValidator
from .moveit import read_request, read_scene, write_request, write_scene
from .objective import SVMotionCostObjective
from .omplapp import OmplAppProblem, check_path, read_cfg, read_path, write_path
from .planner import MetricPlanner, solution_path
from .prefilter import PrefilterDistance, fit_weights, recall
from .prm import PRM, PRMOptions
from .recorder import PropertyRecorder
from .rrt import RRT, RRTOptions
from .rrt_connect import RRTConnect, RRTConnectOptions
from .scene import Box, Cylinder, Mesh, Obstacle, PlanningProblem, Pose, Scene, Sphere
from .se3 import SE3Distance
from .setup import RobotSetup, RobotValidityChecker, make_setup
from .space import SVStateSpace
from .states import StateConverter

__all__ = [
    "PRM",
    "LazyPRM",
    "LazyPRMOptions",
    "RRT",
    "Box",
    "BroadPhase",
    "CSpaceMotionValidator",
    "CollisionChecker",
    "DisplacementBound",
    "EmbeddingCache",
    "EmbeddingDistance",
    "EmbeddingIndex",
    "Cylinder",
    "EuclideanDistance",
    "Mesh",
    "Metric",
    "MetricPlanner",
    "Obstacle",
    "OmplAppProblem",
    "PRMOptions",
    "PlanningProblem",
    "Pose",
    "PrefilterDistance",
    "PropertyRecorder",
    "RRTConnect",
    "RRTConnectOptions",
    "RRTOptions",
    "Roadmap",
    "RobotSetup",
    "RobotValidityChecker",
    "SE3Distance",
    "SVDistance",
    "SVMotionCostObjective",
    "SVStateSpace",
    "Scene",
    "Sphere",
    "StateConverter",
    "Tree",
    "WorkspaceMotionValidator",
    "available_scenes",
    "check_path",
    "fit_weights",
    "generate_problem",
    "generate_scene",
    "make_metric",
    "make_planner",
    "make_setup",
    "path_sv",
    "read_cfg",
    "read_path",
    "read_request",
    "read_scene",
    "recall",
    "register_metric",
    "solution_path",
    "write_path",
    "write_request",
    "write_scene",
]
