"""sv-planning: swept volume as a distance metric for sampling-based motion planning."""

from .errors import (
    ConfigurationError,
    LabelerSettingsError,
    RobotDescriptionError,
    SVPlanningError,
    UnknownRobotError,
)
from .learn import EmbedModel, SVModel, load_pretrained
from .planning import (
    PRM,
    RRT,
    EmbeddingDistance,
    EuclideanDistance,
    Metric,
    PrefilterDistance,
    RRTConnect,
    SVDistance,
    SVMotionCostObjective,
    SVStateSpace,
    generate_problem,
    make_setup,
    register_metric,
)
from .robots import Robot, RobotSpec, available_robots, load_robot
from .sweep import LABELER_VERSION, SweptVolumeLabeler

__version__ = "0.1.0"

__all__ = [
    "LABELER_VERSION",
    "PRM",
    "RRT",
    "ConfigurationError",
    "EmbedModel",
    "EmbeddingDistance",
    "EuclideanDistance",
    "Metric",
    "PrefilterDistance",
    "RRTConnect",
    "SVDistance",
    "SVModel",
    "SVMotionCostObjective",
    "SVStateSpace",
    "LabelerSettingsError",
    "Robot",
    "RobotDescriptionError",
    "RobotSpec",
    "SVPlanningError",
    "SweptVolumeLabeler",
    "UnknownRobotError",
    "available_robots",
    "generate_problem",
    "load_pretrained",
    "load_robot",
    "make_setup",
    "register_metric",
]
