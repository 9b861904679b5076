"""sv-planning: swept volume as a distance metric for sampling-based motion planning."""

from .errors import (
    ConfigurationError,
    LabelerSettingsError,
    RobotDescriptionError,
    SVPlanningError,
    UnknownRobotError,
)
from .robots import Robot, available_robots, load_robot
from .sweep import LABELER_VERSION, SweptVolumeLabeler

__version__ = "0.1.0"

__all__ = [
    "LABELER_VERSION",
    "ConfigurationError",
    "LabelerSettingsError",
    "Robot",
    "RobotDescriptionError",
    "SVPlanningError",
    "SweptVolumeLabeler",
    "UnknownRobotError",
    "available_robots",
    "load_robot",
]
