"""Training the swept-volume embedding: the ``embed`` recipe, distillation, datasets.

Training fits log SV′ to log SV by squared error (relative error, as the pairwise network's
log target), optionally with the ranking term on groups of motions that share their start
(:class:`~sv_planning.learn.ranking.RankingSet`), in the loop the pairwise network trains in
(:func:`~sv_planning.learn.loop.fit`). :func:`distil` labels extra pairs with a pairwise
network, which is cheap and batched, to augment the labeler's rows; :func:`fit_dataset`
trains on a dataset, distilled rows or both, and
:func:`~sv_planning.learn.checkpoint.save_trained` writes the result.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch

from ..errors import SVPlanningError
from ..robots import Robot, load_robot
from .checkpoint import label_section, load_pretrained, robot_section, save_trained
from .embed_model import KIND
from .embed_net import EmbedArchitecture, EmbedNet
from .loop import TrainResult, fit, resolve_device, seeded_split
from .ranking import RankingSet, RankTerm, check_rank_options
from .sv_model import SVModel


@dataclass(frozen=True)
class EmbedConfig:
    """The ``embed`` training recipe.

    Attributes:
        hidden: hidden layer widths.
        dim: d, the length of e(q).
        quad: r, the length of u(q), whose squared distance joins SV′ (0: none).
        fourier: K, waves whose phases follow the shift-invariant coordinates (a free-flying
            body's position), for robots that have such coordinates; ignored for others.
        coupling: C, the rows of G(q), whose (G(q1) − G(q2)) Δx joins the metric's norm
            (:attr:`EmbedArchitecture.coupling`; 0: none).
        frame: F, the rows of H(q), the translation seen from each end
            (:attr:`EmbedArchitecture.frame`), for robots with shift-invariant coordinates;
            ignored for others.
        lr: peak learning rate (AdamW, cosine schedule with a 2 % warm-up).
        weight_decay: AdamW's decoupled weight decay.
        batch_size: pairs per step.
        epochs: passes over the training rows.
        val_fraction: share of the labeler's rows held out to pick the best epoch.
        seed: seeds the split, the initialisation and the batch order.
        rank_weight: weight of the ranking term (0: none; it needs a ranking set).
        rank_groups: groups drawn for the ranking term at each step.
        rank_top: only pairs whose smaller label is among the group's ``rank_top`` count.
        rank_tie: label differences below this relative amount are ties.
        rank_temperature: τ of the smoothed hinge, as a relative SV difference.
    """

    hidden: tuple[int, ...] = (256, 256, 256)
    dim: int = 24
    quad: int = 8
    fourier: int = 16
    coupling: int = 8
    frame: int = 3
    lr: float = 2e-3
    weight_decay: float = 1e-5
    batch_size: int = 1024
    epochs: int = 20
    val_fraction: float = 0.05
    seed: int = 0
    rank_weight: float = 0.0
    rank_groups: int = 16
    rank_top: int | None = 20
    rank_tie: float = 0.01
    rank_temperature: float = 0.02

    def to_dict(self) -> dict:
        """JSON-ready form."""
        d = asdict(self)
        d["hidden"] = list(self.hidden)
        return d


EMBED = EmbedConfig()


def train_embed(
    q1: np.ndarray,
    q2: np.ndarray,
    sv: np.ndarray,
    lower,
    upper,
    config: EmbedConfig = EMBED,
    periodic: tuple[int, ...] = (),
    invariant: tuple[int, ...] = (),
    extra: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
    ranking=None,
    device: str | None = None,
    progress: bool = True,
    log=None,
    init: EmbedNet | None = None,
) -> TrainResult:
    """Fit an :class:`EmbedNet` to labeled motions by squared error of log SV′.

    Args:
        q1: start configurations (n, M) labeled by the labeler.
        q2: end configurations (n, M).
        sv: labels in m³ (n,), all positive.
        lower: the robot's lower bounds, for input normalisation.
        upper: its upper bounds.
        config: the recipe.
        periodic: indices of the revolute coordinates.
        invariant: coordinates SV is invariant to a common offset of.
        extra: more ``(q1, q2, sv)`` rows to train on (e.g. from :func:`distil`); they are
            never in the validation split, which holds labeler rows only.
        ranking: a :class:`~sv_planning.learn.ranking.RankingSet` for ``rank_weight > 0``.
        device: ``"cpu"``, ``"cuda"`` or None (CUDA when present).
        progress: a progress bar over epochs.
        log: called with each epoch's record (dict) if given.
        init: a trained network of the same architecture to start from (fine-tuning); its
            scale is kept.

    Returns:
        The network of the epoch with the lowest validation MRE, its history and timing.
    """
    dev = resolve_device(device)
    q1 = np.asarray(q1, dtype=np.float32)
    q2 = np.asarray(q2, dtype=np.float32)
    sv = np.asarray(sv, dtype=np.float64)
    if q1.shape != q2.shape or q1.ndim != 2 or len(sv) != len(q1) or len(sv) == 0:
        raise SVPlanningError(f"q1 {q1.shape}, q2 {q2.shape} and sv {sv.shape} do not match")
    if not (np.all(sv > 0) and np.isfinite(sv).all()):
        raise SVPlanningError("swept volumes must be positive and finite")
    if config.epochs < 1 or config.batch_size < 1 or not 0 <= config.val_fraction < 1:
        raise SVPlanningError(
            f"epochs and batch_size must be >= 1 and val_fraction in [0, 1), got "
            f"{config.epochs}, {config.batch_size}, {config.val_fraction}"
        )
    check_rank_options(config, ranking, q1.shape[1])  # the network's target is log SV
    val_idx, train_idx = seeded_split(len(sv), config.seed, config.val_fraction)
    tq1, tq2, tsv = q1[train_idx], q2[train_idx], sv[train_idx]
    if extra is not None:
        x1, x2, xs = (np.asarray(v) for v in extra)
        if x1.shape[1:] != q1.shape[1:] or x1.shape != x2.shape or len(xs) != len(x1):
            raise SVPlanningError(f"extra rows {x1.shape}, {x2.shape}, {xs.shape} do not match")
        if not np.all(xs > 0):
            raise SVPlanningError("extra swept volumes must be positive")
        tq1 = np.concatenate([tq1, x1.astype(np.float32)])
        tq2 = np.concatenate([tq2, x2.astype(np.float32)])
        tsv = np.concatenate([tsv, xs])
    arch = EmbedArchitecture(
        dof=q1.shape[1],
        hidden=config.hidden,
        dim=config.dim,
        periodic=periodic,
        invariant=invariant,
        quad=config.quad,
        fourier=config.fourier if invariant else 0,
        coupling=config.coupling,
        frame=config.frame if invariant else 0,
    )
    if init is not None:
        if init.arch != arch:
            raise SVPlanningError(f"init has architecture {init.arch}, the recipe {arch}")
        net = EmbedNet(arch, lower, upper, init.scale)
        net.load_state_dict(init.state_dict())
        net = net.to(dev)
    else:
        net = EmbedNet(arch, lower, upper, float(np.median(tsv))).to(dev)
    t = lambda a: torch.as_tensor(a, device=dev)  # noqa: E731
    target = net.encode_target(t(tsv.astype(np.float32)))
    val = t(q1[val_idx]), t(q2[val_idx]), t(sv[val_idx].astype(np.float32))
    # the ranking term reads only the rank_* fields, which EmbedConfig shares with TrainConfig
    rank_term = RankTerm(ranking, net, config, t) if config.rank_weight > 0 else None
    result = fit(
        net,
        t(tq1),
        t(tq2),
        target,
        val,
        config,
        train_rows=len(target),
        rank_term=rank_term,
        val_loss=False,
        progress=progress,
        desc="train embed",
        log=log,
    )
    result.net = result.net.cpu()
    return result


def distil(
    teacher,
    n: int,
    rng: np.random.Generator,
    local_fraction: float = 0.3,
    local_scale: float = 0.1,
    group_size: int = 1,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``n`` motions drawn like a dataset's and labeled by a pairwise network.

    Args:
        teacher: an :class:`~sv_planning.learn.SVModel` (e.g. ``load_pretrained(r)``).
        n: rows.
        rng: the generator.
        local_fraction: share of short motions (c2 within ``local_scale`` of each range).
        local_scale: half-width of a short motion's step, as a share of each range.
        group_size: rows per shared c1 (``n`` must be a multiple of it).

    Returns:
        ``(q1, q2, sv′)``: configurations (n, M) and the teacher's SV′ (n,), m³.
    """
    if n < 1 or group_size < 1 or n % group_size:
        raise SVPlanningError(f"n ({n}) must be a positive multiple of group_size ({group_size})")
    lower, upper = teacher.lower, teacher.upper
    dof = len(lower)
    q1 = np.repeat(rng.uniform(lower, upper, size=(n // group_size, dof)), group_size, axis=0)
    far = rng.uniform(lower, upper, size=(n, dof))
    step = rng.uniform(-local_scale, local_scale, size=(n, dof)) * (upper - lower)
    near = np.clip(q1 + step, lower, upper)
    local = rng.random(n) < local_fraction
    q2 = np.where(local[:, None], near, far)
    sv = teacher.predict(q1, q2)
    return q1, q2, np.maximum(sv, 1e-9)


def fit_dataset(
    ds=None,
    config: EmbedConfig = EMBED,
    distil_rows: int = 0,
    distil_local_fraction: float = 0.5,
    teacher: str = "default",
    rows: int | None = None,
    robot: str | Robot | None = None,
    ranking=None,
    device: str | None = None,
    progress: bool = True,
    log=None,
    distil_groups: int = 0,
    init: EmbedNet | None = None,
) -> tuple[TrainResult, dict]:
    """Train the embedding on a labeled dataset, on distilled rows, or on both.

    Args:
        ds: a :class:`~sv_planning.learn.Dataset` of the labeler's rows (None: distilled
            rows only, and the validation split is taken from them).
        config: the recipe.
        distil_rows: extra motions labeled by the pretrained pairwise network ``teacher``
            of the robot (0: none), drawn with ``config.seed``.
        distil_local_fraction: their share of short motions (±10 % of each range).
        teacher: the pairwise network that labels them: a pretrained variant of the robot
            (``load_pretrained(robot, teacher)``), or a checkpoint folder (a network trained
            for the robot, e.g. for a URDF of the user's).
        rows: use only the first ``rows`` rows of ``ds``.
        robot: the built-in robot's name, when ``ds`` is None; or the dataset's robot, loaded
            (as ``train`` loads it: a URDF's SRDF and package folders as given), to read its
            joint kinds from (default: rebuilt from the dataset's manifest).
        ranking: a :class:`~sv_planning.learn.ranking.RankingSet` for the ranking term.
        device: the torch device.
        progress: progress bars.
        log: called with each epoch's record.
        distil_groups: when ``ranking`` is None and ``config.rank_weight > 0``, the ranking
            set is this many groups of 100 motions from one start, half of the groups
            uniform and half short, labeled by ``teacher``.
        init: a trained network to fine-tune (see :func:`train_embed`).

    Returns:
        ``(result, dataset)``: the training result and the ``dataset`` section of the
        checkpoint (the labeler's rows and what labeled the distilled ones).
    """
    if ds is None and (robot is None or not distil_rows):
        raise SVPlanningError("without a dataset, give the robot and distil_rows > 0")
    if isinstance(robot, Robot):
        described = robot
    else:
        described = load_robot(ds.robot_spec.without_hash() if ds is not None else robot)
    record: dict = {}
    extra = None
    folder = Path(str(teacher)).is_dir()
    teacher_name = str(teacher) if folder else f"models/{described.name}/{teacher}"
    model = None
    if distil_rows or (ranking is None and distil_groups and config.rank_weight > 0):
        # a folder: a network trained for this robot (refused for another one)
        model = SVModel.load(teacher, described) if folder else load_pretrained(described, teacher)
    if distil_rows:
        rng = np.random.default_rng([config.seed, 7])
        extra = distil(model, int(distil_rows), rng, local_fraction=distil_local_fraction)
        record["distilled"] = {
            "rows": int(distil_rows),
            "teacher": teacher_name,
            "local_fraction": distil_local_fraction,
            "local_scale": 0.1,
            "seed": [config.seed, 7],
        }
    if ds is not None:
        sl = slice(0, rows) if rows else slice(None)
        main = (ds.q1[sl], ds.q2[sl], ds.sv[sl])
        record.update({"digest": ds.digest, "rows": len(main[2]), "spec": ds.manifest["spec"]})
    else:
        main, extra = extra, None
    if ranking is None and distil_groups and config.rank_weight > 0:
        rng = np.random.default_rng([config.seed, 8])
        half = int(distil_groups) // 2
        parts = [distil(model, 100 * k, rng, local_fraction=f, group_size=100)
                 for k, f in ((half, 0.0), (int(distil_groups) - half, 1.0)) if k]  # fmt: skip
        ranking = RankingSet(*(np.concatenate(p) for p in zip(*parts)), size=100)
        record["ranking_distilled"] = {"groups": int(distil_groups), "group_size": 100,
                                       "teacher": teacher_name}  # fmt: skip
    if ranking is not None:
        record["ranking"] = {"rows": len(ranking.sv), "group_size": ranking.size}
    if init is not None:
        record["fine_tuned_from"] = getattr(init, "origin", "a trained embedding")
    result = train_embed(
        *main,
        described.lower,
        described.upper,
        config,
        periodic=described.revolute_coordinates,
        invariant=described.shift_invariant,
        extra=extra,
        ranking=ranking,
        device=device,
        progress=progress,
        log=log,
        init=init,
    )
    return result, record


def save_result(
    path, result: TrainResult, robot: Robot, dataset: dict, config: EmbedConfig,
    label: dict | None = None,
) -> Path:  # fmt: skip
    """Write a :func:`fit_dataset` result as a checkpoint for ``robot`` (a :class:`Robot`).

    ``label``: the labels' settings (:func:`~sv_planning.learn.checkpoint.label_section`;
    default: the labeler's defaults, which the distilled rows' teacher was trained on).
    """
    return save_trained(path, result, robot_section(robot), label or label_section(), dataset,
                        KIND, config)  # fmt: skip
