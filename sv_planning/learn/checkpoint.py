"""Checkpoints of both kinds of network: save, load whichever a folder holds, pretrained ones.

A checkpoint is a folder (:mod:`~sv_planning.learn.checkpoint_io`)::

    model.safetensors    the weights (safetensors: tensors only, nothing to unpickle)
    checkpoint.json      robot, architecture, normalisation or scale, label settings,
                         dataset hash, training recipe and evaluation metrics

Its JSON's ``format`` says which kind of network it holds: a pairwise
:class:`~sv_planning.learn.sv_model.SVModel` (``sv-planning-checkpoint/1``) or an embedding
:class:`~sv_planning.learn.embed_model.EmbedModel` (``sv-planning-embed/1``);
:func:`load_checkpoint` reads it and returns the right one, ``SVModel.load`` and
``EmbedModel.load`` only their own kind. With ``robot=...`` the checkpoint must have been
made for that robot (:func:`~sv_planning.learn.checkpoint_io.check_robot`): its name, dof,
bounds, locked joints and the content hash of its files; a robot whose files changed since
training (same name, other hash) is refused unless ``allow_changed_robot=True``. Every
problem raises :class:`CheckpointError`, a :class:`SVPlanningError`.

:func:`save_trained` writes a training result of either kind with its metadata, which
:func:`robot_section` and :func:`label_section` assemble.
"""

from __future__ import annotations

import importlib.resources
import json
import os
from collections.abc import Mapping
from pathlib import Path

from ..robots import Robot, RobotSpec
from .checkpoint_io import (
    META,
    WEIGHTS,
    CheckpointError,
    check_robot,
    load_folder,
    load_weights,
    read_checkpoint_meta,
    require_sections,
    write_checkpoint,
    write_meta,
)
from .embed_model import FORMAT as EMBED_FORMAT
from .embed_model import KIND, EmbedModel
from .embed_net import EmbedNet
from .loop import TrainResult
from .model import SVNet
from .sv_model import FORMAT, SVModel

__all__ = [
    "EMBED_FORMAT",
    "FORMAT",
    "KINDS",
    "META",
    "MODELS_DIR",
    "WEIGHTS",
    "CheckpointError",
    "SVModel",
    "check_robot",
    "is_embedding_checkpoint",
    "label_section",
    "load_checkpoint",
    "load_pretrained",
    "load_weights",
    "read_checkpoint_meta",
    "robot_section",
    "save_checkpoint",
    "save_embed_checkpoint",
    "save_metrics",
    "save_trained",
    "write_checkpoint",
]

#: The served model of each checkpoint format.
KINDS = {FORMAT: SVModel, EMBED_FORMAT: EmbedModel}


def _models_dir() -> Path:
    """Where the pretrained checkpoints are: inside the installed package, else the checkout.

    A wheel or a plain ``pip install .`` carries the repository's top-level ``models/`` as
    ``sv_planning/models`` (setup.py copies it); an editable install or a source checkout on
    ``sys.path`` reads ``models/`` beside the package.
    """
    packaged = importlib.resources.files("sv_planning") / "models"
    if isinstance(packaged, Path) and packaged.is_dir():
        return packaged
    checkout = Path(__file__).resolve().parents[2] / "models"
    return checkout if checkout.is_dir() else Path(str(packaged))


#: The folder of the pretrained checkpoints, ``ROBOT/VARIANT/`` each.
MODELS_DIR = _models_dir()


def save_checkpoint(
    path: str | os.PathLike,
    net: SVNet,
    robot: dict,
    label: dict,
    dataset: dict | None = None,
    training: dict | None = None,
    metrics: dict | None = None,
) -> Path:
    """Write the pairwise ``net`` and its metadata to the folder ``path`` (created if needed).

    Args:
        path: the checkpoint folder.
        net: the trained network.
        robot: ``{"name", "dof", "lower", "upper", "joint_names"}``, and where known
            ``"spec"`` (``RobotSpec.to_dict()``) and ``"sha256"`` (its content hash), which
            :func:`check_robot` compares (:func:`robot_section` makes it).
        label: the labels' settings, ``{"resolution", "steps", "labeler_version"}``.
        dataset: where the training data came from (manifest digest, rows, command).
        training: the recipe and its history summary.
        metrics: evaluation results.
    """
    meta = {
        "format": FORMAT,
        "robot": robot,
        "architecture": net.arch.to_dict(),
        "normalization": net.norm.to_dict(),
        "label": label,
        "dataset": dataset or {},
        "training": training or {},
        "metrics": metrics or {},
    }
    return write_checkpoint(path, net, meta)


def save_embed_checkpoint(
    path: str | os.PathLike,
    net: EmbedNet,
    robot: dict,
    label: dict,
    dataset: dict | None = None,
    training: dict | None = None,
    metrics: dict | None = None,
) -> Path:
    """Write the embedding ``net`` and its metadata to the folder ``path`` (created if needed).

    Args:
        path: the checkpoint folder.
        net: the trained embedding network.
        robot: ``{"name", "dof", "lower", "upper", "joint_names"}`` (:func:`robot_section`).
        label: the labels' settings, ``{"resolution", "steps", "labeler_version"}``.
        dataset: where the training data came from.
        training: the recipe (``recipe``: ``"embed"``) and its history summary.
        metrics: evaluation results.
    """
    meta = {
        "format": EMBED_FORMAT,
        "kind": KIND,
        "recipe": (training or {}).get("recipe", KIND),
        "robot": robot,
        "architecture": net.arch.to_dict(),
        "scale": net.scale,
        "label": label,
        "dataset": dataset or {},
        "training": training or {},
        "metrics": metrics or {},
    }
    return write_checkpoint(path, net, meta)


def robot_section(robot: Robot | Mapping, spec: RobotSpec | None = None) -> dict:
    """A checkpoint's ``robot`` section: name, dof, bounds, joints, and its spec and hash.

    Args:
        robot: the loaded robot, or a dataset manifest's ``robot`` record.
        spec: the description to record (default: the loaded robot's own; none for a
            record); its ``sha256`` is what :func:`check_robot` compares.
    """
    if isinstance(robot, Robot):
        section = {
            "name": robot.name,
            "dof": robot.dof,
            "lower": [float(x) for x in robot.lower],
            "upper": [float(x) for x in robot.upper],
            "joint_names": list(robot.joint_names),
        }
        spec = robot.spec if spec is None else spec
    else:
        section = {k: robot[k] for k in ("name", "dof", "lower", "upper", "joint_names")}
    if spec is not None:
        section.update(spec=spec.to_dict(), sha256=spec.sha256)
    return section


def label_section(manifest: Mapping | None = None) -> dict:
    """A checkpoint's ``label`` section: the labels' resolution, steps and labeler version.

    From a dataset's ``manifest``; None for rows the labeler's defaults describe (distilled
    ones: the teacher's labels were made so).
    """
    if manifest is None:
        from ..sweep import LABELER_VERSION

        return {"resolution": 0.025, "steps": 100, "labeler_version": LABELER_VERSION}
    spec = manifest["spec"]
    return {
        "resolution": spec["resolution"],
        "steps": spec["steps"],
        "labeler_version": manifest["labeler_version"],
    }


def save_trained(
    path: str | os.PathLike,
    result: TrainResult,
    robot: dict,
    label: dict,
    dataset: dict,
    recipe: str,
    config,
    **training,
) -> Path:
    """Write a training result of either kind as a checkpoint, its metadata assembled here.

    Args:
        path: the checkpoint folder.
        result: what :func:`~sv_planning.learn.train.train` or
            :func:`~sv_planning.learn.embed_train.train_embed` returned.
        robot: the ``robot`` section (:func:`robot_section`).
        label: the ``label`` section (:func:`label_section`).
        dataset: the ``dataset`` section: where the training rows came from.
        recipe: the recipe's name (``"embed"`` for the embedding).
        config: the recipe (its ``to_dict()`` is recorded).
        training: more of the ``training`` section, recorded before the history (e.g.
            ``device``).
    """
    section = {
        "recipe": recipe,
        "config": config.to_dict(),
        "seconds": result.seconds,
        "best_epoch": result.best_epoch,
        "epochs_run": len(result.history),
        "train_rows": result.train_rows,
        "val_rows": result.val_rows,
        **training,
        "history": result.history,
    }
    save = save_embed_checkpoint if isinstance(result.net, EmbedNet) else save_checkpoint
    return save(path, result.net, robot=robot, label=label, dataset=dataset, training=section)


def save_metrics(path: str | os.PathLike, metrics: dict) -> None:
    """Replace the evaluation metrics stored in a checkpoint's JSON (atomically).

    The checkpoint may hold a pairwise network or an embedding.
    """
    path = Path(path)
    meta = read_checkpoint_meta(path, tuple(KINDS), ())
    require_sections(path, meta, KINDS[meta["format"]].SECTIONS)
    meta["metrics"] = metrics
    write_meta(path, meta)


def load_checkpoint(
    path: str | os.PathLike, robot: Robot | None = None, allow_changed_robot: bool = False
) -> SVModel | EmbedModel:
    """A pairwise :class:`SVModel` or an :class:`EmbedModel`, whichever the folder holds.

    Args:
        path: the checkpoint folder.
        robot: the robot to plan for; the checkpoint must have been made for it.
        allow_changed_robot: accept ``robot`` when only its files' content hash differs
            from the checkpoint's, with a warning; later checks of the model accept it too.

    Raises:
        CheckpointError: missing or corrupt files, an unknown format, weights that do not
            match the architecture, or a checkpoint for another robot.
    """
    return load_folder(path, KINDS, robot, allow_changed_robot)


def load_pretrained(
    robot: str | Robot, variant: str = "default", allow_changed_robot: bool = False
) -> SVModel | EmbedModel:
    """The pretrained checkpoint shipped in ``models/`` for a built-in robot.

    Args:
        robot: ``"lshape"``, ``"iiwa14"`` or ``"panda"``, or the loaded robot.
        variant: ``"default"`` (paper-size network), ``"fast"`` (the small one),
            ``"fast1"`` (the small one evaluated in one order of the pair: half the cost),
            or ``"embed"`` (the swept-volume embedding: an :class:`EmbedModel` instead of an
            :class:`SVModel`).
        allow_changed_robot: see :func:`load_checkpoint`.
    """
    name = robot.name if isinstance(robot, Robot) else str(robot)
    path = MODELS_DIR / name / variant
    if not path.is_dir():
        have = sorted(
            f"{p.parent.name}/{p.name}" for p in MODELS_DIR.glob("*/*") if (p / META).exists()
        )
        raise CheckpointError(
            f"no pretrained {variant!r} model for {name!r} in {MODELS_DIR}; "
            f"available: {', '.join(have) or 'none'}"
        )
    return load_checkpoint(
        path, robot if isinstance(robot, Robot) else None, allow_changed_robot=allow_changed_robot
    )


def is_embedding_checkpoint(path: str | os.PathLike) -> bool:
    """Whether the folder ``path`` holds an embedding checkpoint (by its metadata's format)."""
    try:
        return json.loads((Path(path) / META).read_text()).get("format") == EMBED_FORMAT
    except (OSError, ValueError, AttributeError):
        return False
