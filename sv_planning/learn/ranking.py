"""The ranking term: the order of SV′ among motions that share their start.

A recipe with ``rank_weight > 0`` (:class:`~sv_planning.learn.train.TrainConfig`,
:class:`~sv_planning.learn.embed_train.EmbedConfig`) adds a ranking term, trained on a
:class:`RankingSet`: groups of short motions that share their start (a query and its
candidates, as ``DatasetSpec(group_size=...)`` makes them). A planner asks the metric which
of a node's neighbours is nearest, so what matters there is the order of SV′ among motions
from one configuration, not its absolute error. Each step draws ``rank_groups`` groups and
adds, for every pair (i, j) of a group whose labels differ by more than ``rank_tie``
(relative) and whose smaller one is among the group's ``rank_top`` smallest,

    τ · softplus((f_i - f_j) / τ),     f = the network's encoded (log) output,

with ``sv_i < sv_j``: a smoothed hinge on the pairs the network orders wrongly, in the
units of the squared-error term; ``τ`` is ``rank_temperature`` relative SV in those
units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch

from ..errors import SVPlanningError


@dataclass(frozen=True)
class RankingSet:
    """Groups of labeled motions that share their start, for the ranking term.

    Attributes:
        q1: start configurations (n, M); rows ``g·size .. (g+1)·size - 1`` share theirs.
        q2: end configurations (n, M).
        sv: labels in m³ (n,).
        size: rows per group (the dataset's ``group_size``).
    """

    q1: np.ndarray
    q2: np.ndarray
    sv: np.ndarray
    size: int

    @classmethod
    def from_dataset(cls, ds) -> RankingSet:
        """The groups of a dataset made with ``group_size > 1``."""
        size = int(ds.manifest["spec"].get("group_size", 1))
        if size < 2:
            raise SVPlanningError(
                "a ranking set needs groups of motions that share their start: label it "
                "with a group size of at least 2"
            )
        return cls(ds.q1, ds.q2, ds.sv, size)

    def check(self, dof: int) -> None:
        """Raise :class:`SVPlanningError` unless the arrays are groups of ``dof`` motions."""
        q1, q2, sv = self.q1, self.q2, self.sv
        if q1.shape != q2.shape or q1.ndim != 2 or q1.shape[1] != dof or len(sv) != len(q1):
            raise SVPlanningError(
                f"ranking set: q1 {q1.shape}, q2 {q2.shape} and sv {np.shape(sv)} do not "
                f"match {dof} degrees of freedom"
            )
        if self.size < 2 or len(sv) % self.size or len(sv) == 0:
            raise SVPlanningError(
                f"ranking set: {len(sv)} rows are not whole groups of {self.size} (>= 2)"
            )
        if not np.all(np.asarray(sv) > 0):
            raise SVPlanningError("ranking set: swept volumes must be positive")
        starts = np.asarray(q1).reshape(-1, self.size, dof)
        if not np.all(starts == starts[:, :1]):
            raise SVPlanningError("ranking set: the motions of a group must share their start")


def check_rank_options(config, ranking: RankingSet | None, dof: int, log_target: bool = True):
    """Raise :class:`SVPlanningError` unless ``config``'s ``rank_*`` fields make a ranking term.

    ``config`` is a recipe with ``rank_weight``, ``rank_groups``, ``rank_top``, ``rank_tie``
    and ``rank_temperature``; with ``rank_weight > 0`` it needs ``ranking`` (groups of
    ``dof`` motions) and, as the term compares log SV, a network with a log target
    (``log_target``).
    """
    if config.rank_weight < 0 or not math.isfinite(config.rank_weight):
        raise SVPlanningError(f"rank_weight must be >= 0, got {config.rank_weight}")
    if config.rank_weight == 0:
        return
    if not log_target:
        raise SVPlanningError("the ranking term needs the log target (target='log')")
    if ranking is None:
        raise SVPlanningError("rank_weight > 0 needs a ranking set (groups of motions)")
    ranking.check(dof)
    top_ok = config.rank_top is None or config.rank_top >= 1
    temperature = config.rank_temperature
    if config.rank_groups < 1 or not top_ok or not (temperature > 0 and math.isfinite(temperature)):
        raise SVPlanningError(
            "rank_groups and rank_top must be >= 1 and rank_temperature > 0, got "
            f"{config.rank_groups}, {config.rank_top}, {config.rank_temperature}"
        )
    if not config.rank_tie >= 0:
        raise SVPlanningError(f"rank_tie must be >= 0, got {config.rank_tie}")


class RankTerm:
    """The ranking term of the module docstring, over groups drawn from a :class:`RankingSet`.

    Args:
        ranking: the groups.
        net: the network being trained: its ``raw`` output and ``encode_target`` (the
            units the term is in; log SV for both kinds of network).
        config: a recipe with the ``rank_*`` fields (:func:`check_rank_options`).
        t: makes a tensor on the training device from an array.
    """

    def __init__(self, ranking: RankingSet, net, config, t):
        size = ranking.size
        self.q1 = t(np.asarray(ranking.q1, dtype=np.float32).reshape(-1, size, ranking.q1.shape[1]))
        self.q2 = t(np.asarray(ranking.q2, dtype=np.float32).reshape(self.q1.shape))
        sv = t(np.asarray(ranking.sv, dtype=np.float32).reshape(-1, size))
        self.target = net.encode_target(sv.reshape(-1)).reshape(sv.shape)
        # relative SV differences as differences of the encoded target (log SV / std)
        unit = float(
            net.encode_target(sv.new_tensor([math.e])) - net.encode_target(sv.new_tensor([1.0]))
        )
        self.tie = unit * math.log1p(config.rank_tie)
        self.tau = unit * math.log1p(config.rank_temperature)
        order = torch.argsort(torch.argsort(self.target, dim=1), dim=1)  # rank within group
        top = config.rank_top if config.rank_top is not None else size
        self.in_top = order < top
        self.net, self.groups = net, min(config.rank_groups, sv.shape[0])

    def __call__(self, gen: torch.Generator) -> torch.Tensor:
        """The term on ``rank_groups`` groups drawn with ``gen`` (a scalar tensor)."""
        pick = torch.randperm(self.q1.shape[0], generator=gen)[: self.groups].to(self.q1.device)
        q1, q2, target = self.q1[pick], self.q2[pick], self.target[pick]
        dof = q1.shape[-1]
        f = self.net.raw(q1.reshape(-1, dof), q2.reshape(-1, dof)).reshape(target.shape)
        dt = target[:, :, None] - target[:, None, :]
        df = f[:, :, None] - f[:, None, :]
        mask = (dt < -self.tie) & self.in_top[pick][:, :, None]  # i is smaller, and in the top
        hinge = self.tau * torch.nn.functional.softplus(df / self.tau)
        return (hinge * mask).sum() / mask.sum().clamp(min=1)
