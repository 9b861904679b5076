"""The training loop that fits both kinds of network: split, schedule, epochs, best epoch.

:func:`~sv_planning.learn.train.train` (the pairwise :class:`~sv_planning.learn.model.SVNet`)
and :func:`~sv_planning.learn.embed_train.train_embed` (the
:class:`~sv_planning.learn.embed_net.EmbedNet`) each build their network and its target,
then hand both to :func:`fit`: squared error of the network's ``raw`` output against the
encoded target, plus the ranking term (:mod:`~sv_planning.learn.ranking`), AdamW or SGD,
a cosine schedule with a 2 % warm-up, one seeded batch order per epoch, and the weights of
the epoch with the lowest validation MRE. Both rely on the same draws for a seed: the split
(:func:`seeded_split`), then the network's initialisation, then each epoch's order.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from ..errors import SVPlanningError
from .ranking import RankTerm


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


@dataclass
class TrainResult:
    """A trained network (pairwise or embedding) with its history and timing.

    Attributes:
        net: the network, holding the weights of its best validation epoch (the last epoch
            without a validation split).
        history: one record per epoch run: ``epoch``, ``train_loss``, ``lr``, and where they
            apply ``rank_loss``, ``val_loss`` and ``val_mre``.
        seconds: the training time.
        best_epoch: the epoch whose weights ``net`` holds.
        train_rows: rows trained on.
        val_rows: rows held out for validation.
    """

    net: torch.nn.Module
    history: list[dict]
    seconds: float
    best_epoch: int
    train_rows: int
    val_rows: int


def seeded_split(rows: int, seed: int, val_fraction: float) -> tuple[np.ndarray, np.ndarray]:
    """Seed torch with ``seed`` and split ``rows`` rows: ``(validation, training)`` indices.

    The first of a training run's draws: the network is initialised after it, from the
    seeded torch generator.
    """
    rng = np.random.default_rng(seed)
    torch.manual_seed(seed)
    order = rng.permutation(rows)
    n_val = int(round(val_fraction * rows))
    return order[:n_val], order[n_val:]


def _mre(pred: torch.Tensor, sv: torch.Tensor) -> float:
    return float(((pred - sv).abs() / sv).mean())


def fit(
    net: torch.nn.Module,
    q1: torch.Tensor,
    q2: torch.Tensor,
    target: torch.Tensor,
    val: tuple[torch.Tensor, torch.Tensor, torch.Tensor],
    config,
    *,
    train_rows: int,
    optimizer: str = "adamw",
    schedule: str = "cosine",
    patience: int | None = None,
    rank_term: RankTerm | None = None,
    val_loss: bool = True,
    progress: bool = True,
    desc: str = "train",
    log=None,
    state_dir: str | os.PathLike | None = None,
    state_fingerprint: str | None = None,
) -> TrainResult:
    """Train ``net`` on ``(q1, q2) -> target`` (tensors on the training device).

    Args:
        net: the network (on the device): ``raw(q1, q2)`` is compared with ``target``,
            ``net(q1, q2)`` (SV′ in m³) with the validation labels, ``encode_target`` turns
            labels into the target's units.
        q1: training start configurations (n, M).
        q2: training end configurations (n, M).
        target: the encoded labels (n,).
        val: ``(q1, q2, sv)`` of the validation rows (empty for none), sv in m³.
        config: the recipe: ``epochs``, ``batch_size``, ``lr``, ``weight_decay``, ``seed``,
            ``rank_weight`` are read.
        train_rows: the training rows the result reports.
        optimizer: ``"adamw"`` or ``"sgd"`` (plain SGD at ``config.lr``).
        schedule: ``"cosine"`` (with a 2 % warm-up) or ``"constant"``.
        patience: epochs without a better validation MRE before stopping (None: never).
        rank_term: the ranking term, weighted by ``config.rank_weight`` (None: none).
        val_loss: also record the validation loss in the target's units.
        progress: a progress bar over epochs.
        desc: the progress bar's title.
        log: called with each epoch's record (dict) if given.
        state_dir: a folder for the training state, written after every epoch; a run given
            a folder that holds the state of the same ``state_fingerprint`` continues from
            it, to the same weights as an uninterrupted run.
        state_fingerprint: the digest of the recipe and data (:func:`fingerprint`).

    Raises:
        SVPlanningError: an unknown optimizer or schedule, a diverged loss, or a state of
            another run in ``state_dir``.
    """
    if optimizer == "adamw":
        opt = torch.optim.AdamW(net.parameters(), lr=config.lr, weight_decay=config.weight_decay)
    elif optimizer == "sgd":
        opt = torch.optim.SGD(net.parameters(), lr=config.lr)
    else:
        raise SVPlanningError(f"optimizer must be 'adamw' or 'sgd', got {optimizer!r}")
    steps_per_epoch = math.ceil(len(target) / config.batch_size)
    total = steps_per_epoch * config.epochs
    warmup = max(1, int(0.02 * total))
    if schedule == "cosine":
        sched = torch.optim.lr_scheduler.LambdaLR(
            opt,
            lambda s: (
                min(1.0, (s + 1) / warmup) * 0.5 * (1 + math.cos(math.pi * min(1.0, s / total)))
            ),
        )
    elif schedule == "constant":
        sched = None
    else:
        raise SVPlanningError(f"schedule must be 'cosine' or 'constant', got {schedule!r}")
    vq1, vq2, vsv = val
    n_val = len(vsv)

    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=config.epochs, unit="epoch", desc=desc)
    history: list[dict] = []
    best = (math.inf, 0, None)
    first = 1
    if state_dir is not None:
        restored = load_state(Path(state_dir), state_fingerprint, net, opt, q1.device)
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
        and patience is not None
        and history
        and (history[-1]["epoch"] - best[1] >= patience)
    )
    for epoch in range(first, config.epochs + 1) if not stopped else ():
        net.train()
        # each epoch's order depends on the seed and the epoch only, so a resumed run
        # draws the same batches as an uninterrupted one
        gen = torch.Generator(device="cpu").manual_seed(config.seed * 1_000_003 + epoch)
        perm = torch.randperm(len(target), generator=gen).to(q1.device)
        running, seen, rank_running = 0.0, 0, 0.0
        for s in range(steps_per_epoch):
            idx = perm[s * config.batch_size : (s + 1) * config.batch_size]
            loss = torch.nn.functional.mse_loss(net.raw(q1[idx], q2[idx]), target[idx])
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
                if val_loss:
                    record["val_loss"] = float(
                        torch.nn.functional.mse_loss(
                            net.encode_target(pred), net.encode_target(vsv)
                        )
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
            save_state(Path(state_dir), state_fingerprint, net, opt, history, best)
        if log is not None:
            log(record)
        if bar is not None:
            bar.update(1)
            bar.set_postfix({k: f"{v:.4g}" for k, v in record.items() if k != "epoch"})
        if n_val and patience is not None and epoch - best[1] >= patience:
            break
    if bar is not None:
        bar.close()
    seconds = time.perf_counter() - start
    best_epoch = history[-1]["epoch"] if history else 0
    if best[2] is not None:
        net.load_state_dict(best[2])
        best_epoch = best[1]
    net.eval()
    return TrainResult(net, history, seconds, best_epoch, train_rows, n_val)


# ---- training state (for resuming) -----------------------------------------------------------

STATE_WEIGHTS = "state.safetensors"
STATE_META = "state.json"


def fingerprint(config, q1, q2, sv, *ranking) -> str:
    """A digest of a recipe and its data: what a saved training state must have been made from."""
    h = hashlib.sha256(json.dumps(config.to_dict(), sort_keys=True).encode())
    for a in (q1, q2, sv, *ranking):
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def save_state(folder: Path, fingerprint, net, opt, history, best) -> None:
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


def load_state(folder: Path, fingerprint, net, opt, dev):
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
