"""Robots: kinematics (Pinocchio), collision geometry (Coal) and configuration bounds.

Built-in robots, URDFs and free-flying bodies from mesh files (:mod:`.mesh`).
"""

from .mesh import (
    OmplappRobot,
    TriangleMesh,
    collada_up_axis,
    mesh_body,
    read_mesh,
    read_omplapp_robot,
)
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
    "OmplappRobot",
    "Robot",
    "RobotChangedError",
    "RobotSpec",
    "TriangleMesh",
    "available_robots",
    "collada_up_axis",
    "example_robot_data_share",
    "load_robot",
    "load_urdf",
    "mesh_body",
    "read_mesh",
    "read_omplapp_robot",
    "robot_spec",
]
