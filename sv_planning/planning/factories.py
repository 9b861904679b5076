"""Planners, metrics and networks by the names ``plan``, ``benchmark`` and ``demo`` take.

:func:`make_planner` and :func:`register_metric` (our planners in one line),
:func:`make_metric` (a distance by name), :func:`load_model` (a checkpoint folder or a
pretrained variant), :func:`tree_range` (the tree planners' longest step) and
:func:`validator_name` (how a setup checks motions, for reports).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from ompl import base as ob
from ompl import geometric as og

from ..errors import PlanningError
from .lazy_prm import LazyPRM
from .metric import Metric
from .planner import MetricPlanner
from .prm import PRM
from .rrt import RRT
from .rrt_connect import BACKOFF, RRTConnect

#: The metrics :func:`make_metric` makes, in the order ``plan --metric`` lists them.
METRICS = ("sv", "euclidean", "se3", "prefilter", "embedding", "prefilter-embedding")

#: The planners ``plan`` and ``benchmark`` offer.
PLANNERS = (
    "prm", "prmcomponents", "lazyprm", "lazyprmheaviest", "rrt", "rrtretry", "rrtconnect",
    "rrtconnectbackoff",
)  # fmt: skip

#: Planners that take a ``range`` (their longest step).
TREE_PLANNERS = ("rrt", "rrtretry", "rrtconnect", "rrtconnectbackoff")

#: every name :func:`make_planner` takes
NAMES = ("prm", "prmradius", "prmcomponents", "lazyprm", "lazyprmheaviest", "rrt", "rrtretry",
         "rrtconnect", "rrtconnectbackoff")  # fmt: skip

# the planners whose name is their class; the other names are a class with an option set
_CLASSES: dict[str, type[MetricPlanner]] = {
    "prm": PRM,
    "lazyprm": LazyPRM,
    "rrt": RRT,
    "rrtconnect": RRTConnect,
}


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
    if key not in _CLASSES:
        raise PlanningError(f"unknown planner {name!r}; expected one of {', '.join(NAMES)}")
    return _CLASSES[key](si, metric, **options)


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


def validator_name(ss) -> str:
    """How a setup checks motions, e.g. ``"C-space 0.005"`` or ``"workspace 0.07 m"``."""
    if ss.motion_validator is not None:
        return f"workspace {ss.motion_validator.resolution:g} m"
    return f"C-space {ss.getSpaceInformation().getStateValidityCheckingResolution():g}"


def tree_range(spec: str | float | None, si=None) -> tuple[str, float | None]:
    """The tree planners' longest step: ``(spec, C-space length)``.

    ``spec`` is a C-space length (``"1.3"``) or a share of ``si``'s maximum extent
    (``"10%"``); None is OMPL's default, ``"20%"``. Without ``si`` a share's length is None
    (the spec is only checked).

    Raises:
        PlanningError: not a positive finite length or share.
    """
    text = "20%" if spec is None else str(spec).strip()
    try:
        value = float(text.removesuffix("%"))
    except ValueError:
        value = float("nan")
    if not (np.isfinite(value) and value > 0):
        raise PlanningError(
            f"range must be a positive C-space length or a share such as '10%', got {spec!r}"
        )
    if not text.endswith("%"):
        return f"{value:g}", value
    return f"{value:g}%", value / 100 * si.getMaximumExtent() if si is not None else None


def load_model(robot, model: str, allow_changed_robot: bool = False):
    """The network ``model`` names: a checkpoint folder, else a pretrained variant.

    A folder may hold a pairwise SV′ network (:class:`~sv_planning.learn.SVModel`) or an
    embedding (:class:`~sv_planning.learn.EmbedModel`, from ``train --recipe embed``: the
    metric of ``embedding``). ``allow_changed_robot`` accepts a checkpoint whose robot's
    files hashed otherwise (see :meth:`~sv_planning.learn.SVModel.load`).

    Raises:
        CheckpointError: no such variant, or a checkpoint for another robot.
    """
    from ..learn import load_checkpoint, load_pretrained

    path = Path(model)
    if path.is_dir():
        return load_checkpoint(path, robot, allow_changed_robot=allow_changed_robot)
    return load_pretrained(robot, model, allow_changed_robot=allow_changed_robot)


def make_metric(name: str, robot, model=None, seed: int = 0, width: int | None = None):
    """The metric ``plan --metric`` and ``benchmark --metrics`` name, for ``robot``.

    ``sv``: SV′ of the pairwise ``model``; ``euclidean``; ``prefilter``: ``model`` ranking
    the candidates of a fitted weighted Euclidean distance; ``se3``: OMPL's
    ``SE3StateSpace`` distance, for a free-flying body; ``embedding``: SV′ of
    ``model`` when it is an embedding, else of the pretrained ``models/ROBOT/embed`` (φ
    cached per node); ``prefilter-embedding``: ``model`` ranking the candidates of the
    pretrained embedding.

    Raises:
        PlanningError: an unknown name, a pairwise metric with an embedding for ``model``,
            or ``embedding`` for a robot that ships no embedding and no embedding given.
    """
    # the learning package loads torch: imported when a metric is made, not with planning
    from ..learn import CheckpointError, EmbedModel, load_pretrained
    from .embedding import EmbeddingDistance
    from .metric import EuclideanDistance, SVDistance
    from .prefilter import EMBED_WIDTH, WIDTH, PrefilterDistance
    from .se3 import SE3Distance

    embedded = isinstance(model, EmbedModel)
    if embedded and name in ("sv", "prefilter", "prefilter-embedding"):
        where = model.path or "the model"
        raise PlanningError(
            f"the {name} metric needs a pairwise SV′ network, and {where} is a swept-volume "
            "embedding: use the embedding metric with it, or give a pairwise network"
        )

    if name == "euclidean":
        return EuclideanDistance(robot.dof)
    if name == "se3":
        return SE3Distance(robot)
    if name == "sv":
        return SVDistance(model, robot)
    if name == "prefilter":
        return PrefilterDistance(model, width=width or WIDTH, robot=robot, seed=seed)
    if name in ("embedding", "prefilter-embedding"):
        try:
            embedding = model if embedded else load_pretrained(robot, "embed")
        except CheckpointError as exc:
            raise PlanningError(
                f"{exc}; for a robot of your own, train an embedding (sv-planning train "
                "--recipe embed ... --out DIR) and give its folder as the model (--model DIR), "
                "or choose another metric"
            ) from exc
        if name == "embedding":
            return EmbeddingDistance(embedding, robot)
        return PrefilterDistance(
            model, width=width or EMBED_WIDTH, robot=robot, embedding=embedding
        )
    raise PlanningError(f"unknown metric {name!r}: expected {', '.join(METRICS)}")
