"""Collision checking of a robot against itself and a scene, with Pinocchio and Coal.

The robot's :class:`~pinocchio.GeometryModel` (self-collision pairs already pruned by the
SRDF and by adjacency) is copied, the scene's obstacles are added as geometries fixed to the
world, and one pair is added for every moving robot geometry and every obstacle. Geometries
fixed to the world on the robot's side (the Panda's ``panda_link0``) are not paired with the
scene: they never move, and a base standing on a table would make every state invalid.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..robots import Robot
from .scene import Scene


class CollisionChecker:
    """``is_valid(q)``: no self-collision and no collision with the scene.

    Attributes:
        robot: the robot.
        scene: the obstacles.
        geometry_model: robot geometries followed by one geometry per obstacle.
        checks: the number of configurations checked so far.
    """

    def __init__(self, robot: Robot, scene: Scene | None = None):
        self.robot = robot
        self.scene = scene if scene is not None else Scene()
        gm = robot.collision_model.copy()
        robot_geoms = [k for k, g in enumerate(gm.geometryObjects) if g.parentJoint != 0]
        self.obstacle_ids = []
        for ob in self.scene.obstacles:
            geom = pin.GeometryObject(f"scene/{ob.name}", 0, 0, ob.pose.se3(), ob.coal_shape())
            self.obstacle_ids.append(gm.addGeometryObject(geom))
        for k in robot_geoms:
            for j in self.obstacle_ids:
                gm.addCollisionPair(pin.CollisionPair(k, j))
        self.geometry_model = gm
        self._data = robot.model.createData()
        self._geom_data = pin.GeometryData(gm)
        self._direct = robot.model.nq == robot.dof
        self.checks = 0

    def __repr__(self) -> str:
        return (
            f"CollisionChecker({self.robot.name!r}, obstacles={len(self.scene)}, "
            f"pairs={len(self.geometry_model.collisionPairs)})"
        )

    def is_valid(self, q) -> bool:
        """True if configuration ``q`` (dof,) is free of self- and scene collisions.

        ``q`` is not validated (this is the inner loop of planning): pass float64 (dof,).
        """
        self.checks += 1
        qp = q if self._direct else self.robot.to_pinocchio(q)
        return not pin.computeCollisions(
            self.robot.model, self._data, self.geometry_model, self._geom_data, qp, True
        )

    def valid(self, q) -> np.ndarray:
        """Validity of many configurations (n, dof) as a boolean array (n,)."""
        arr = self.robot.check_configurations(q)
        return np.fromiter((self.is_valid(row) for row in arr), dtype=bool, count=len(arr))

    def motion_valid(self, q1, q2, resolution: float) -> bool:
        """True if the straight line from ``q1`` to ``q2`` is valid at every ``resolution`` step.

        ``resolution`` is a C-space (Euclidean) distance between checked states.
        """
        a, b = np.asarray(q1, dtype=np.float64), np.asarray(q2, dtype=np.float64)
        steps = max(1, int(np.ceil(np.linalg.norm(b - a) / resolution)))
        for t in np.linspace(0.0, 1.0, steps + 1):
            if not self.is_valid(a + t * (b - a)):
                return False
        return True
