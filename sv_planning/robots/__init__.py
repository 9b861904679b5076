"""Robots: kinematics (Pinocchio), collision geometry (Coal) and configuration bounds."""

from .registry import (
    available_robots,
    example_robot_data_share,
    load_robot,
    load_urdf,
    robot_spec,
)
from .robot import Robot
from .spec import RobotChangedError, RobotSpec

__all__ = [
    "Robot",
    "RobotChangedError",
    "RobotSpec",
    "available_robots",
    "example_robot_data_share",
    "load_robot",
    "load_urdf",
    "robot_spec",
]
