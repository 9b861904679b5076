"""Training an :class:`SVNet` on a labeled dataset.

Two named recipes:

``PAPER``
    the paper's: (c1, c2) inputs, raw SV target, squared error, plain SGD at learning
    rate 0.1, batch 100, 500 epochs, no validation split.
``DEFAULT``
    the recipe measured best in ``docs/learning.md``: midpoint/difference inputs, a
    symmetric network, log-SV target (so squared error weighs relative error), AdamW with a
    cosine schedule, and early stopping on a validation split.

A recipe with ``rank_weight > 0`` adds the ranking term of :mod:`~sv_planning.learn.ranking`
on groups of motions that share their start. The epochs themselves run in
:func:`~sv_planning.learn.loop.fit`, which the embedding's training shares.
"""

from __future__ import annotations

import os
from dataclasses import asdict, dataclass, replace

import numpy as np
import torch

from ..errors import SVPlanningError
from .loop import TrainResult, fingerprint, fit, resolve_device, seeded_split
from .model import Architecture, Normalization, SVNet, target_statistics
from .ranking import RankingSet, RankTerm, check_rank_options

__all__ = [
    "DEFAULT",
    "FAST",
    "FAST_ONE_ORDER",
    "PAPER",
    "RECIPES",
    "RankingSet",
    "TrainConfig",
    "TrainResult",
    "resolve_device",
    "train",
]


@dataclass(frozen=True)
class TrainConfig:
    """A training recipe.

    Attributes:
        hidden: hidden layer widths.
        features: ``"pair"`` or ``"midpoint"``.
        symmetric: average the network over both orders of the pair.
        both_orders: train on every training pair in both orders (SV(c1, c2) =
            SV(c2, c1)), so that a network evaluated in one order, half the cost of the
            symmetric average, learns to give either order the same value; an epoch then
            passes over twice the rows.
        target: ``"linear"`` or ``"log"``.
        standardize: standardise the target with the training set's mean and deviation.
        optimizer: ``"adamw"`` or ``"sgd"``.
        lr: peak learning rate.
        weight_decay: AdamW's decoupled weight decay.
        batch_size: pairs per step.
        epochs: passes over the training rows (an upper bound with early stopping).
        schedule: ``"cosine"`` (with a 2 % warm-up) or ``"constant"``.
        val_fraction: share of the rows held out for validation and early stopping.
        patience: epochs without a better validation error before stopping (None: never).
        seed: seeds the split, the initialisation and the batch order.
        rank_weight: weight of the ranking term (0: none; it needs a :class:`RankingSet`).
        rank_groups: groups drawn for the ranking term at each step.
        rank_top: only pairs whose smaller label is among the group's ``rank_top``
            smallest count (the neighbours a planner would pick); None for all pairs.
        rank_tie: pairs whose labels differ by less than this relative amount are ties.
        rank_temperature: τ, as a relative SV difference.
    """

    hidden: tuple[int, ...] = (1024, 512, 256)
    features: str = "midpoint"
    symmetric: bool = True
    both_orders: bool = False
    target: str = "log"
    standardize: bool = True
    optimizer: str = "adamw"
    lr: float = 1e-3
    weight_decay: float = 1e-4
    batch_size: int = 512
    epochs: int = 150
    schedule: str = "cosine"
    val_fraction: float = 0.1
    patience: int | None = 25
    seed: int = 0
    rank_weight: float = 0.0
    rank_groups: int = 8
    rank_top: int | None = 20
    rank_tie: float = 0.01
    rank_temperature: float = 0.02

    def to_dict(self) -> dict:
        """JSON-ready form."""
        d = asdict(self)
        d["hidden"] = list(self.hidden)
        return d


DEFAULT = TrainConfig()
PAPER = TrainConfig(
    features="pair",
    symmetric=False,
    target="linear",
    standardize=False,
    optimizer="sgd",
    lr=0.1,
    weight_decay=0.0,
    batch_size=100,
    epochs=500,
    schedule="constant",
    val_fraction=0.0,
    patience=None,
)
#: The small network for planning (see docs/learning.md for how it was chosen).
FAST = replace(DEFAULT, hidden=(128, 128))
#: FAST evaluated in one order of the pair, trained on both: half its cost per query. Half
#: the epochs over twice the rows: as many steps.
FAST_ONE_ORDER = replace(FAST, symmetric=False, both_orders=True, epochs=50, patience=13)
RECIPES = {"default": DEFAULT, "paper": PAPER, "fast": FAST, "fast1": FAST_ONE_ORDER}


def train(
    q1: np.ndarray,
    q2: np.ndarray,
    sv: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    config: TrainConfig = DEFAULT,
    device: str | None = None,
    progress: bool = True,
    log=None,
    periodic: tuple[int, ...] = (),
    invariant: tuple[int, ...] = (),
    state_dir: str | os.PathLike | None = None,
    ranking: RankingSet | None = None,
) -> TrainResult:
    """Fit an :class:`SVNet` to labeled motions.

    Args:
        q1: start configurations (n, M).
        q2: end configurations (n, M).
        sv: labels in m³ (n,), all positive.
        lower: the robot's lower bounds, for input normalisation.
        upper: its upper bounds.
        config: the recipe.
        device: ``"cpu"``, ``"cuda"`` or None for CUDA when present.
        progress: show a progress bar over epochs.
        log: called with each epoch's record (dict) if given.
        periodic: indices of the revolute coordinates (used by ``"trig"`` features).
        invariant: coordinates SV is invariant to a common offset of (used by the
            ``"midpoint"`` and ``"trig"`` features).
        state_dir: a folder for the training state, written after every epoch; a run
            given a folder that holds the state of the same recipe on the same data
            continues from it, to the same weights as an uninterrupted run.
        ranking: the groups of the ranking term (needed when ``config.rank_weight > 0``).

    Returns:
        The network holding the weights of its best validation epoch (the last epoch
        without a validation split), its per-epoch history and the training time.
    """
    dev = resolve_device(device)
    q1 = np.asarray(q1, dtype=np.float32)
    q2 = np.asarray(q2, dtype=np.float32)
    sv = np.asarray(sv, dtype=np.float64)
    if q1.shape != q2.shape or q1.ndim != 2 or len(sv) != len(q1):
        raise SVPlanningError(f"q1 {q1.shape}, q2 {q2.shape} and sv {sv.shape} do not match")
    if not np.all(sv > 0):
        raise SVPlanningError("swept volumes must be positive")
    check_rank_options(config, ranking, q1.shape[1], log_target=config.target == "log")
    val_idx, train_idx = seeded_split(len(sv), config.seed, config.val_fraction)

    arch = Architecture(
        dof=q1.shape[1],
        hidden=config.hidden,
        features=config.features,
        symmetric=config.symmetric,
        target=config.target,
        periodic=periodic if config.features in ("trig", "path") else (),
        invariant=invariant if config.features != "pair" else (),
    )
    if config.standardize:
        mean, std = target_statistics(sv[train_idx], config.target)
    else:
        mean, std = 0.0, 1.0
    net = SVNet(arch, Normalization(lower, upper, mean, std)).to(dev)

    t = lambda a: torch.as_tensor(a, device=dev)  # noqa: E731
    tq1, tq2 = t(q1[train_idx]), t(q2[train_idx])
    tsv = t(sv[train_idx].astype(np.float32))
    if config.both_orders:
        tq1, tq2, tsv = torch.cat([tq1, tq2]), torch.cat([tq2, tq1]), torch.cat([tsv, tsv])
    val = t(q1[val_idx]), t(q2[val_idx]), t(sv[val_idx].astype(np.float32))
    rank_term = RankTerm(ranking, net, config, t) if config.rank_weight > 0 else None
    ranked = (ranking.q1, ranking.q2, ranking.sv) if rank_term is not None else ()
    return fit(
        net,
        tq1,
        tq2,
        net.encode_target(tsv),
        val,
        config,
        train_rows=len(train_idx),
        optimizer=config.optimizer,
        schedule=config.schedule,
        patience=config.patience,
        rank_term=rank_term,
        progress=progress,
        log=log,
        state_dir=state_dir,
        state_fingerprint=fingerprint(config, q1, q2, sv, *ranked),
    )
