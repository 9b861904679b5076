"""The one exception family of sv-planning.

Every error a user can cause (a bad configuration, an unknown robot, a broken robot
description, a non-positive resolution) raises a subclass of :class:`SVPlanningError`
whose message names the offending value and what was expected instead.
"""

from __future__ import annotations


class SVPlanningError(Exception):
    """Base class of every error raised by sv-planning for bad input."""


class UnknownRobotError(SVPlanningError, KeyError):
    """A robot name that is neither built in nor a path to a URDF file."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class RobotDescriptionError(SVPlanningError):
    """A URDF/SRDF that is missing, malformed or uses unsupported features."""


class ConfigurationError(SVPlanningError, ValueError):
    """Configurations of the wrong shape, non-finite, or outside the robot's bounds."""


class LabelerSettingsError(SVPlanningError, ValueError):
    """A non-positive grid resolution or number of interpolation steps."""


class SceneError(SVPlanningError, ValueError):
    """A scene (MoveIt PlanningScene YAML or obstacle) that is missing, malformed or unknown."""


class RequestError(SVPlanningError, ValueError):
    """A motion plan request whose joints, fields or values do not fit the robot."""


class MetricError(SVPlanningError, ValueError):
    """A distance metric that does not fit the robot or state space, or bad metric options."""


class PlanningError(SVPlanningError, ValueError):
    """A planner name or option that is not valid, or a setup that cannot plan."""
