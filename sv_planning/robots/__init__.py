"""Robots: kinematics (Pinocchio), collision geometry (Coal) and configuration bounds."""

from .registry import available_robots, example_robot_data_share, load_robot, load_urdf
from .robot import Robot

__all__ = ["Robot", "available_robots", "example_robot_data_share", "load_robot", "load_urdf"]
