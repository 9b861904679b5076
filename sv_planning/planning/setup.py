"""`make_setup`: an OMPL ``SimpleSetup`` for a :class:`Robot` in a scene.

The state space is a ``RealVectorStateSpace(dof)`` with the robot's bounds, so OMPL's
straight-line interpolation is exactly the motion the swept-volume labels describe. The
validity checker is a Python ``ob.StateValidityChecker`` (self-collision and scene collision
through :class:`CollisionChecker`). Motions are checked at the states of OMPL's discrete
motion validator at the checking resolution (states a fixed C-space distance apart), by a
:class:`~sv_planning.planning.motion.CSpaceMotionValidator` that hands each motion's states
to the checker in one call, or, with ``workspace_resolution=δ``, by a
:class:`~sv_planning.planning.motion.WorkspaceMotionValidator` at states between which no
point of the robot moves more than δ metres.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from ompl import base as ob
from ompl import geometric as og

from ..errors import PlanningError, SceneError
from ..robots import Robot
from .collision import CollisionChecker
from .motion import CSpaceMotionValidator, WorkspaceMotionValidator
from .scene import PlanningProblem, Scene
from .states import StateConverter

#: Default distance between checked states along a motion, as a fraction of the space's
#: maximum extent (OMPL's ``longest_valid_segment_fraction``; MoveIt's default).
RESOLUTION = 0.005


class RobotValidityChecker(ob.StateValidityChecker):
    """OMPL validity checker that asks a :class:`CollisionChecker` about each state."""

    def __init__(self, si: ob.SpaceInformation, checker: CollisionChecker):
        super().__init__(si)
        self.checker = checker
        self._convert = StateConverter(si.getStateSpace())

    def isValid(self, state: ob.State) -> bool:  # noqa: N802 (OMPL's name)
        """True if ``state`` is collision-free."""
        return self.checker.is_valid(self._convert.to_array(state))


class RobotSetup(og.SimpleSetup):
    """An ``og.SimpleSetup`` that also knows its robot, scene and collision checker.

    Attributes:
        robot: the robot.
        scene: the obstacles.
        checker: the collision checker behind the validity checker (its ``checks`` counts
            every state OMPL or a planner validated).
        convert: numpy <-> OMPL state conversions for this space.
        motion_validator: the :class:`WorkspaceMotionValidator` when one was asked for,
            else None (C-space steps, as OMPL's discrete validator).
        cspace_validator: the :class:`CSpaceMotionValidator` installed when no workspace
            validator was asked for, else None.
    """

    def __init__(self, space: ob.StateSpace, robot: Robot, scene: Scene):
        super().__init__(space)
        self.robot = robot
        self.scene = scene
        self.space = space
        self.convert = StateConverter(space)
        self.checker = CollisionChecker(robot, scene)
        self.validity_checker = RobotValidityChecker(self.getSpaceInformation(), self.checker)
        self.setStateValidityChecker(self.validity_checker)
        self.motion_validator: WorkspaceMotionValidator | None = None
        self.cspace_validator: CSpaceMotionValidator | None = None

    def setStateValidityChecker(self, checker) -> None:  # noqa: N802 (OMPL's name)
        """Set the validity checker; another than the robot's makes motions go state by state.

        The motion validators ask :attr:`checker` about a motion's states in one call; with
        another validity checker the C-space validator asks that one about each state
        instead, so that it decides.
        """
        super().setStateValidityChecker(checker)
        validator = getattr(self, "cspace_validator", None)
        if validator is not None:
            validator.per_state = None if checker is self.validity_checker else checker

    def state(self, q) -> ob.State:
        """A new OMPL state holding configuration ``q`` (checked against the bounds)."""
        return self.convert.to_state(self.robot.check_configurations(q)[0])

    def set_start_and_goal(self, start, goal) -> None:
        """Set the query from two configurations (dof,).

        A value at most :data:`~sv_planning.robots.robot.CLAMP_TOLERANCE` outside a joint's
        limits is moved onto the limit with a :class:`~sv_planning.robots.robot.BoundsWarning`;
        further out it raises :class:`~sv_planning.errors.ConfigurationError`.
        """
        start = self.robot.clamp_configuration(start, "start")
        goal = self.robot.clamp_configuration(goal, "goal")
        self.setStartAndGoalStates(self.state(start), self.state(goal))

    def solution(self) -> np.ndarray:
        """The waypoints of the solution path, (n, dof); empty (0, dof) if there is none."""
        if not self.haveSolutionPath():
            return np.empty((0, self.robot.dof))
        return self.convert.path_to_array(self.getSolutionPath())

    def is_valid(self, q) -> bool:
        """Validity of one configuration, as the planners see it."""
        return self.checker.is_valid(self.robot.check_configurations(q)[0])

    def segment_count(self, q1, q2) -> int:
        """The segments the installed motion validator checks ``q1 -> q2`` in.

        The workspace validator's ``ceil(bound / δ)``, else OMPL's ``validSegmentCount``
        (the C-space distance over the longest valid segment).
        """
        q1, q2 = np.asarray(q1, dtype=np.float64), np.asarray(q2, dtype=np.float64)
        if self.motion_validator is not None:
            return self.motion_validator.segment_count(q1, q2)
        a, b = self.convert.to_state(q1), self.convert.to_state(q2)
        return max(1, int(self.space.validSegmentCount(a, b)))

    def interpolated(self, waypoints) -> np.ndarray:
        """The states along ``waypoints`` (n, dof) at the motion validator's resolution.

        Each motion between consecutive waypoints is cut into :meth:`segment_count`
        equal segments; the states are returned in path order, every waypoint included
        once, (m, dof). The motion validator checks exactly these states.
        """
        q = np.asarray(waypoints, dtype=np.float64).reshape(-1, self.robot.dof)
        if len(q) < 2:
            return q.copy()
        parts = [q[:1]]
        for a, b in zip(q[:-1], q[1:]):
            n = self.segment_count(a, b)
            t = np.arange(1, n + 1)[:, None] / n
            part = a + t * (b - a)
            part[-1] = b
            parts.append(part)
        return np.concatenate(parts)


def robot_space(robot: Robot) -> ob.RealVectorStateSpace:
    """A ``RealVectorStateSpace(dof)`` with the robot's bounds and joint names."""
    space = ob.RealVectorStateSpace(robot.dof)
    _bound(space, robot)
    return space


def _bound(space: ob.RealVectorStateSpace, robot: Robot) -> None:
    bounds = ob.RealVectorBounds(robot.dof)
    for i in range(robot.dof):
        bounds.setLow(i, float(robot.lower[i]))
        bounds.setHigh(i, float(robot.upper[i]))
    space.setBounds(bounds)
    for i, name in enumerate(robot.joint_names):
        space.setDimensionName(i, name)


def make_setup(
    robot: Robot,
    scene: Scene | PlanningProblem | str | os.PathLike | None = None,
    *,
    start=None,
    goal=None,
    resolution: float = RESOLUTION,
    space: ob.RealVectorStateSpace | None = None,
    workspace_resolution: float | None = None,
) -> RobotSetup:
    """An ``og.SimpleSetup`` for ``robot`` among the obstacles of ``scene``.

    Args:
        robot: the robot.
        scene: a :class:`Scene`, a :class:`PlanningProblem` (its start and goal are set too),
            the path of a MoveIt PlanningScene YAML file, or None for no obstacles.
        start: start configuration (dof,), optional.
        goal: goal configuration (dof,), optional (both or neither).
        resolution: distance between states checked along a motion, as a fraction of the
            space's maximum extent.
        space: a ``RealVectorStateSpace`` subclass to use (e.g. :class:`SVStateSpace`);
            its bounds are set to the robot's.
        workspace_resolution: δ in metres: check motions at states between which no point
            of the robot moves more than δ (a :class:`WorkspaceMotionValidator`), instead of
            at ``resolution`` steps in C-space. None (the default) keeps OMPL's validator.

    Returns:
        A :class:`RobotSetup` (an ``og.SimpleSetup``); call ``setPlanner`` and ``solve``.

    Raises:
        SceneError: a scene argument that is neither a Scene nor a readable YAML file.
        PlanningError: a bad resolution or workspace resolution, a space of the wrong
            dimension, or only one of ``start`` and ``goal``.
    """
    from .moveit import read_scene

    if isinstance(scene, PlanningProblem):
        if scene.robot and scene.robot != robot.name:
            raise PlanningError(f"the problem is for {scene.robot!r}, not for {robot.name!r}")
        start = scene.start if start is None else start
        goal = scene.goal if goal is None else goal
        scene = scene.scene
    elif isinstance(scene, (str, os.PathLike)):
        if not Path(scene).is_file():
            raise SceneError(f"scene file not found: {scene}")
        scene = read_scene(scene)
    elif scene is None:
        scene = Scene()
    elif not isinstance(scene, Scene):
        raise SceneError(f"scene must be a Scene, a PlanningProblem or a YAML path, got {scene!r}")
    if not (isinstance(resolution, (int, float)) and 0 < resolution <= 1):
        raise PlanningError(f"resolution must be a fraction in (0, 1], got {resolution!r}")
    if (start is None) != (goal is None):
        raise PlanningError("give both start and goal, or neither")
    if space is None:
        space = robot_space(robot)
    else:
        if space.getDimension() != robot.dof:
            raise PlanningError(
                f"the state space has {space.getDimension()} dimensions, {robot.name} has "
                f"{robot.dof} degrees of freedom"
            )
        _bound(space, robot)
    ss = RobotSetup(space, robot, scene)
    si = ss.getSpaceInformation()
    si.setStateValidityCheckingResolution(float(resolution))
    if workspace_resolution is not None:
        ss.motion_validator = WorkspaceMotionValidator(si, ss.checker, workspace_resolution)
        si.setMotionValidator(ss.motion_validator)
    else:
        ss.cspace_validator = CSpaceMotionValidator(si, ss.checker)
        si.setMotionValidator(ss.cspace_validator)
    if start is not None:
        ss.set_start_and_goal(start, goal)
    return ss
