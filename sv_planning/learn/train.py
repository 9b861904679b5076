"""Training an :class:`SVNet` on a labeled dataset.

Two named recipes:

``PAPER``
    the paper's: (c1, c2) inputs, raw SV target, squared error, plain SGD at learning
    rate 0.1, batch 100, 500 epochs, no validation split.
``DEFAULT``
    the recipe measured best in ``docs/learning.md``: midpoint/difference inputs, a
    symmetric network, log-SV target (so squared error weighs relative error), AdamW with a
    cosine schedule, and early stopping on a validation split.

A recipe with ``rank_weight > 0`` adds a ranking term, trained on a :class:`RankingSet`:
groups of short motions that share their start (a query and its candidates, as
``DatasetSpec(group_size=...)`` makes them). A planner asks the metric which of a node's
neighbours is nearest, so what matters there is the order of SV′ among motions from one
configuration, not its absolute error. Each step draws ``rank_groups`` groups and adds,
for every pair (i, j) of a group whose labels differ by more than ``rank_tie`` (relative)
and whose smaller one is among the group's ``rank_top`` smallest,

    τ · softplus((f_i - f_j) / τ),     f = the network's encoded (standardised log) output,

with ``sv_i < sv_j``: a smoothed hinge on the pairs the network orders wrongly, in the
units of the squared-error term; ``τ`` is ``rank_temperature`` relative SV in those
units.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np
import torch

from ..errors import SVPlanningError
from .model import Architecture, Normalization, SVNet, target_statistics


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


def resolve_device(device: str | None) -> torch.device:
    """``"cpu"``, ``"cuda"``, or None (CUDA when present)."""
    if device is None:
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if device.startswith("cuda") and not torch.cuda.is_available():
        raise SVPlanningError(f"device {device!r} asked for, but CUDA is not available here")
    try:
        return torch.device(device)
    except RuntimeError as exc:
        raise SVPlanningError(f"unknown device {device!r}: {exc}") from exc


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


@dataclass
class TrainResult:
    """A trained network with its history and timing."""

    net: SVNet
    history: list[dict]
    seconds: float
    best_epoch: int
    train_rows: int
    val_rows: int


def _mre(pred: torch.Tensor, sv: torch.Tensor) -> float:
    return float(((pred - sv).abs() / sv).mean())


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
    if config.rank_weight < 0 or not math.isfinite(config.rank_weight):
        raise SVPlanningError(f"rank_weight must be >= 0, got {config.rank_weight}")
    if config.rank_weight > 0:
        if config.target != "log":
            raise SVPlanningError("the ranking term needs the log target (target='log')")
        if ranking is None:
            raise SVPlanningError("rank_weight > 0 needs a ranking set (groups of motions)")
        ranking.check(q1.shape[1])
        top_ok = config.rank_top is None or config.rank_top >= 1
        if config.rank_groups < 1 or not top_ok or config.rank_temperature <= 0:
            raise SVPlanningError(
                "rank_groups and rank_top must be >= 1 and rank_temperature > 0, got "
                f"{config.rank_groups}, {config.rank_top}, {config.rank_temperature}"
            )
        if config.rank_tie < 0:
            raise SVPlanningError(f"rank_tie must be >= 0, got {config.rank_tie}")
    rng = np.random.default_rng(config.seed)
    torch.manual_seed(config.seed)
    order = rng.permutation(len(sv))
    n_val = int(round(config.val_fraction * len(sv)))
    val_idx, train_idx = order[:n_val], order[n_val:]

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
    target = net.encode_target(tsv)
    vq1, vq2, vsv = t(q1[val_idx]), t(q2[val_idx]), t(sv[val_idx].astype(np.float32))
    rank_term = None
    if config.rank_weight > 0:
        rank_term = _RankTerm(ranking, net, config, t)

    if config.optimizer == "adamw":
        opt = torch.optim.AdamW(net.parameters(), lr=config.lr, weight_decay=config.weight_decay)
    elif config.optimizer == "sgd":
        opt = torch.optim.SGD(net.parameters(), lr=config.lr)
    else:
        raise SVPlanningError(f"optimizer must be 'adamw' or 'sgd', got {config.optimizer!r}")
    steps_per_epoch = math.ceil(len(tsv) / config.batch_size)
    total = steps_per_epoch * config.epochs
    warmup = max(1, int(0.02 * total))
    if config.schedule == "cosine":
        sched = torch.optim.lr_scheduler.LambdaLR(
            opt,
            lambda s: (
                min(1.0, (s + 1) / warmup) * 0.5 * (1 + math.cos(math.pi * min(1.0, s / total)))
            ),
        )
    elif config.schedule == "constant":
        sched = None
    else:
        raise SVPlanningError(f"schedule must be 'cosine' or 'constant', got {config.schedule!r}")

    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=config.epochs, unit="epoch", desc="train")
    history: list[dict] = []
    best = (math.inf, 0, None)
    first = 1
    fingerprint = _fingerprint(
        config, q1, q2, sv, *((ranking.q1, ranking.q2, ranking.sv) if rank_term is not None else ())
    )
    if state_dir is not None:
        restored = _load_state(Path(state_dir), fingerprint, net, opt, dev)
        if restored is not None:
            history, best = restored
            first = len(history) + 1
            if sched is not None:
                sched.last_epoch = (first - 1) * steps_per_epoch
            if bar is not None:
                bar.update(first - 1)
    start = time.perf_counter()
    epoch = first - 1
    stopped = (
        n_val
        and config.patience is not None
        and history
        and (history[-1]["epoch"] - best[1] >= config.patience)
    )
    for epoch in range(first, config.epochs + 1) if not stopped else ():
        net.train()
        # each epoch's order depends on the seed and the epoch only, so a resumed run
        # draws the same batches as an uninterrupted one
        gen = torch.Generator(device="cpu").manual_seed(config.seed * 1_000_003 + epoch)
        perm = torch.randperm(len(tsv), generator=gen).to(dev)
        running, seen, rank_running = 0.0, 0, 0.0
        for s in range(steps_per_epoch):
            idx = perm[s * config.batch_size : (s + 1) * config.batch_size]
            loss = torch.nn.functional.mse_loss(net.raw(tq1[idx], tq2[idx]), target[idx])
            if rank_term is not None:
                rank_loss = rank_term(gen)
                rank_running += float(rank_loss.detach())
                loss = loss + config.rank_weight * rank_loss
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            if sched is not None:
                sched.step()
            running += float(loss.detach()) * len(idx)
            seen += len(idx)
        if not math.isfinite(running):
            raise SVPlanningError(f"training diverged at epoch {epoch} (loss is not finite)")
        record = {"epoch": epoch, "train_loss": running / seen, "lr": opt.param_groups[0]["lr"]}
        if rank_term is not None:
            record["rank_loss"] = rank_running / steps_per_epoch
        if n_val:
            net.eval()
            with torch.no_grad():
                pred = net(vq1, vq2)
                record["val_loss"] = float(
                    torch.nn.functional.mse_loss(net.encode_target(pred), net.encode_target(vsv))
                )
                record["val_mre"] = _mre(pred, vsv)
            if record["val_mre"] < best[0]:
                best = (
                    record["val_mre"],
                    epoch,
                    {k: v.clone() for k, v in net.state_dict().items()},
                )
        history.append(record)
        if state_dir is not None:
            _save_state(Path(state_dir), fingerprint, net, opt, history, best)
        if log is not None:
            log(record)
        if bar is not None:
            bar.update(1)
            bar.set_postfix({k: f"{v:.4g}" for k, v in record.items() if k != "epoch"})
        if n_val and config.patience is not None and epoch - best[1] >= config.patience:
            break
    if bar is not None:
        bar.close()
    seconds = time.perf_counter() - start
    best_epoch = history[-1]["epoch"] if history else 0
    if best[2] is not None:
        net.load_state_dict(best[2])
        best_epoch = best[1]
    net.eval()
    return TrainResult(net, history, seconds, best_epoch, len(train_idx), n_val)


# ---- training state (for resuming) -----------------------------------------------------------

STATE_WEIGHTS = "state.safetensors"
STATE_META = "state.json"


class _RankTerm:
    """The ranking term of the module docstring, over groups drawn from a :class:`RankingSet`."""

    def __init__(self, ranking: RankingSet, net: SVNet, config: TrainConfig, t):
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
        pick = torch.randperm(self.q1.shape[0], generator=gen)[: self.groups].to(self.q1.device)
        q1, q2, target = self.q1[pick], self.q2[pick], self.target[pick]
        dof = q1.shape[-1]
        f = self.net.raw(q1.reshape(-1, dof), q2.reshape(-1, dof)).reshape(target.shape)
        dt = target[:, :, None] - target[:, None, :]
        df = f[:, :, None] - f[:, None, :]
        mask = (dt < -self.tie) & self.in_top[pick][:, :, None]  # i is smaller, and in the top
        hinge = self.tau * torch.nn.functional.softplus(df / self.tau)
        return (hinge * mask).sum() / mask.sum().clamp(min=1)


def _fingerprint(config: TrainConfig, q1, q2, sv, *ranking) -> str:
    h = hashlib.sha256(json.dumps(config.to_dict(), sort_keys=True).encode())
    for a in (q1, q2, sv, *ranking):
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def _save_state(folder: Path, fingerprint, net, opt, history, best) -> None:
    """Weights, best weights and optimizer tensors as safetensors; the rest as JSON."""
    from safetensors.torch import save_file

    folder.mkdir(parents=True, exist_ok=True)
    tensors = {f"net.{k}": v.detach().cpu().contiguous() for k, v in net.state_dict().items()}
    if best[2] is not None:
        tensors.update({f"best.{k}": v.detach().cpu().contiguous() for k, v in best[2].items()})
    opt_state = opt.state_dict()
    scalars = {}
    for idx, st in opt_state["state"].items():
        for name, value in st.items():
            if torch.is_tensor(value):
                tensors[f"opt.{idx}.{name}"] = value.detach().cpu().contiguous()
            else:
                scalars[f"{idx}.{name}"] = value
    meta = {
        "fingerprint": fingerprint,
        "history": history,
        "best": [best[0], best[1]],
        "param_groups": opt_state["param_groups"],
        "opt_scalars": scalars,
    }
    tmp_w, tmp_m = folder / f".{STATE_WEIGHTS}.tmp", folder / f".{STATE_META}.tmp"
    save_file(tensors, tmp_w)
    tmp_m.write_text(json.dumps(meta))
    os.replace(tmp_w, folder / STATE_WEIGHTS)
    os.replace(tmp_m, folder / STATE_META)


def _load_state(folder: Path, fingerprint, net, opt, dev):
    """Restore a saved state into ``net`` and ``opt``; None when there is none to resume."""
    from safetensors.torch import load_file

    meta_file, weights = folder / STATE_META, folder / STATE_WEIGHTS
    if not meta_file.exists() or not weights.exists():
        return None
    try:
        meta = json.loads(meta_file.read_text())
        tensors = load_file(weights)
    except Exception as exc:  # a torn or corrupt state: refuse rather than guess
        raise SVPlanningError(f"cannot read the training state in {folder}: {exc}") from exc
    if meta.get("fingerprint") != fingerprint:
        raise SVPlanningError(
            f"{folder} holds the state of another training run (other recipe or data); "
            "remove it or train into another folder"
        )
    net.load_state_dict({k[4:]: v.to(dev) for k, v in tensors.items() if k.startswith("net.")})
    best_weights = {k[5:]: v.to(dev) for k, v in tensors.items() if k.startswith("best.")}
    state: dict = {}
    for key, value in tensors.items():
        if key.startswith("opt."):
            _, idx, name = key.split(".", 2)
            state.setdefault(int(idx), {})[name] = value if name == "step" else value.to(dev)
    for key, value in meta["opt_scalars"].items():
        idx, name = key.split(".", 1)
        state.setdefault(int(idx), {})[name] = value
    opt.load_state_dict({"state": state, "param_groups": meta["param_groups"]})
    best = (meta["best"][0], meta["best"][1], best_weights or None)
    return meta["history"], best
