"""`register_metric` and `make_planner`: our planners by name, in one line."""

from __future__ import annotations

from ompl import base as ob
from ompl import geometric as og

from ..errors import PlanningError
from .lazy_prm import LazyPRM
from .metric import Metric
from .planner import MetricPlanner
from .prm import PRM
from .rrt import RRT
from .rrt_connect import BACKOFF, RRTConnect

PLANNERS: dict[str, type[MetricPlanner]] = {
    "prm": PRM,
    "lazyprm": LazyPRM,
    "rrt": RRT,
    "rrtconnect": RRTConnect,
}

#: every name :func:`make_planner` takes
NAMES = ("prm", "prmradius", "prmcomponents", "lazyprm", "lazyprmheaviest", "rrt", "rrtretry",
         "rrtconnect", "rrtconnectbackoff")  # fmt: skip


def make_planner(
    name: str, si: ob.SpaceInformation, metric: Metric | None = None, **options
) -> MetricPlanner:
    """One of our planners by name.

    Names: ``prm``, ``prmradius``, ``prmcomponents`` (PRM spending its k motions per node
    on components it is not in yet), ``lazyprm``, ``lazyprmheaviest`` (Lazy PRM checking the
    heaviest edge first), ``rrt``, ``rrtretry`` (RRT whose goal samples always steer from
    the nearest node, as OMPL's RRT), ``rrtconnect``, ``rrtconnectbackoff`` (RRT-Connect
    trying a step a quarter as long when a step collides).

    Raises:
        PlanningError: an unknown name or option.
    """
    key = str(name).lower().replace("-", "").replace("_", "")
    if key == "prmradius":
        return PRM(si, metric, connection="radius", **options)
    if key == "prmcomponents":
        return PRM(si, metric, connection="components", **options)
    if key == "lazyprmheaviest":
        return LazyPRM(si, metric, check_order="heaviest", **options)
    if key == "rrtretry":
        return RRT(si, metric, retry_goal=True, **options)
    if key == "rrtconnectbackoff":
        return RRTConnect(si, metric, **{"backoff": BACKOFF, **options})
    if key not in PLANNERS:
        raise PlanningError(f"unknown planner {name!r}; expected one of {', '.join(NAMES)}")
    return PLANNERS[key](si, metric, **options)


def register_metric(
    ss: og.SimpleSetup, metric: Metric, planner: str = "prm", **options
) -> MetricPlanner:
    """Give ``ss`` our planner ``planner`` using ``metric``; returns the planner.

    ``register_metric(ss, SVDistance(model))`` is short for
    ``ss.setPlanner(PRM(ss.getSpaceInformation(), metric=SVDistance(model)))``.
    """
    if not isinstance(metric, Metric):
        raise PlanningError(f"metric must be a Metric, got {type(metric).__name__}")
    p = make_planner(planner, ss.getSpaceInformation(), metric, **options)
    ss.setPlanner(p)
    return p
