"""Checkpoint folders on disk: JSON metadata and safetensors weights, nothing to unpickle.

A checkpoint is a folder::

    model.safetensors    the weights (safetensors: tensors only, nothing to unpickle)
    checkpoint.json      its format, the robot, the network's shape and what it was trained on

This module reads and writes such folders for every kind of network: :func:`read_checkpoint_meta`
checks the JSON, :func:`load_weights` the weights against the network the JSON describes,
:func:`check_robot` the robot the checkpoint was made for, and :func:`load_folder` does all
three in that order for whichever kind of model the folder's format names. Every problem
raises :class:`CheckpointError`, a :class:`SVPlanningError`.
"""

from __future__ import annotations

import json
import os
from collections.abc import Collection, Mapping
from pathlib import Path

import numpy as np
import torch
from safetensors import SafetensorError
from safetensors.torch import load_file, save_file

from .._warn import warn
from ..errors import SVPlanningError
from ..robots import Robot, robot_spec

WEIGHTS = "model.safetensors"
META = "checkpoint.json"


class CheckpointError(SVPlanningError):
    """A checkpoint that is missing, corrupt, or made for another robot."""


def write_checkpoint(path: str | os.PathLike, net: torch.nn.Module, meta: dict) -> Path:
    """Write ``net``'s weights (safetensors) and ``meta`` (JSON) into the folder ``path``.

    Each file is written beside its final name and renamed into place, so an interrupted
    write leaves the previous checkpoint, not a torn one.
    """
    path = Path(path)
    path.mkdir(parents=True, exist_ok=True)
    state = {k: v.detach().cpu().contiguous() for k, v in net.state_dict().items()}
    tmp_w, tmp_m = path / f".{WEIGHTS}.tmp", path / f".{META}.tmp"
    save_file(state, tmp_w)
    tmp_m.write_text(json.dumps(meta, indent=1) + "\n")
    os.replace(tmp_w, path / WEIGHTS)
    os.replace(tmp_m, path / META)
    return path


def write_meta(path: str | os.PathLike, meta: dict) -> None:
    """Replace the JSON of the checkpoint folder ``path`` by ``meta`` (atomically)."""
    path = Path(path)
    tmp = path / f".{META}.tmp"
    tmp.write_text(json.dumps(meta, indent=1) + "\n")
    os.replace(tmp, path / META)


def read_checkpoint_meta(path: Path, fmt: str | Collection[str], sections) -> dict:
    """The JSON of a checkpoint folder, checked for its format (one of ``fmt``) and ``sections``."""
    path = Path(path)
    formats = (fmt,) if isinstance(fmt, str) else tuple(fmt)
    meta_file = path / META
    if not meta_file.is_file():
        raise CheckpointError(f"{path} is not a checkpoint: {META} not found")
    try:
        meta = json.loads(meta_file.read_text())
    except (OSError, json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise CheckpointError(f"{meta_file} is not valid JSON: {exc}") from exc
    if not isinstance(meta, dict) or meta.get("format") not in formats:
        got = meta.get("format") if isinstance(meta, dict) else None
        wanted = repr(formats[0]) if len(formats) == 1 else f"one of {formats!r}"
        raise CheckpointError(f"{meta_file} has format {got!r}, expected {wanted}")
    require_sections(path, meta, sections)
    return meta


def require_sections(path: Path, meta: dict, sections) -> None:
    """Raise :class:`CheckpointError` unless the JSON ``meta`` of ``path`` has ``sections``."""
    for key in sections:
        if key not in meta:
            raise CheckpointError(f"{Path(path) / META} has no {key!r} section")


def load_weights(path: Path, net: torch.nn.Module) -> None:
    """Load ``path``'s safetensors weights into ``net``: shapes checked, finite, no pickle."""
    weights = Path(path) / WEIGHTS
    if not weights.is_file():
        raise CheckpointError(f"{path} has no {WEIGHTS}")
    try:
        state = load_file(weights)
    except (SafetensorError, OSError, ValueError) as exc:
        raise CheckpointError(f"{weights} is not a readable safetensors file: {exc}") from exc
    expected = {k: tuple(v.shape) for k, v in net.state_dict().items()}
    got = {k: tuple(v.shape) for k, v in state.items()}
    if expected != got:
        bad = sorted(set(expected) ^ set(got)) or [k for k in expected if expected[k] != got[k]]
        raise CheckpointError(
            f"{weights} does not fit the architecture in {META} (mismatch in {bad[:3]})"
        )
    if not all(torch.isfinite(v).all() for v in state.values()):
        raise CheckpointError(f"{weights} holds non-finite weights")
    net.load_state_dict(state)


def check_robot(meta: dict, robot: Robot, path, allow_changed_robot: bool = False) -> None:
    """Raise :class:`CheckpointError` unless ``meta`` describes ``robot``.

    The robot must have the checkpoint's name, dof, bounds and locked joints. Where both
    the checkpoint and the robot record a content hash of the robot's files, the hashes
    must agree too; with ``allow_changed_robot`` a differing hash only warns.
    """
    r = meta["robot"]
    if r.get("name") != robot.name or int(r.get("dof", -1)) != robot.dof:
        raise CheckpointError(
            f"checkpoint {path} was made for {r.get('name')!r} ({r.get('dof')} DOF), "
            f"not for {robot.name!r} ({robot.dof} DOF)"
        )
    if not (
        np.allclose(r["lower"], robot.lower, atol=1e-9)
        and np.allclose(r["upper"], robot.upper, atol=1e-9)
    ):
        raise CheckpointError(
            f"checkpoint {path} was made for other bounds of {robot.name!r}: "
            f"{r['lower']}..{r['upper']}"
        )
    made = robot_spec(r["spec"]) if r.get("spec") is not None else None
    have = robot.spec
    if made is not None and have is not None and not (made.is_builtin or have.is_builtin):
        if dict(made.locked_joints) != dict(have.locked_joints):
            raise CheckpointError(
                f"checkpoint {path} was made for {robot.name!r} with locked joints "
                f"{dict(made.locked_joints)}, not {dict(have.locked_joints)}"
            )
    recorded = r.get("sha256")
    current = have.sha256 if have is not None else None
    if recorded and current and recorded != current:
        message = (
            f"checkpoint {path} was made for {robot.name!r} whose files (URDF, SRDF, meshes) "
            f"hashed to {recorded[:12]}...; {have} hashes to {current[:12]}...: the robot "
            "changed since training"
        )
        if not allow_changed_robot:
            raise CheckpointError(
                f"{message}; retrain on labels of this robot, or pass "
                "allow_changed_robot=True (--allow-changed-robot) to use the checkpoint anyway"
            )
        warn(f"{message}; used anyway (allow_changed_robot)")


def load_folder(
    path: str | os.PathLike,
    kinds: Mapping[str, type],
    robot: Robot | None = None,
    allow_changed_robot: bool = False,
):
    """The model of the checkpoint folder ``path``, of the class its format names in ``kinds``.

    Each class of ``kinds`` (format -> class) has ``SECTIONS`` (the JSON sections it needs),
    ``network(path, meta)`` (the untrained network the JSON describes, or a
    :class:`CheckpointError`) and ``__init__(net, meta, path)``. The JSON is checked first,
    then the network it describes, then (with ``robot``) the robot, and only then are the
    weights read.

    Raises:
        CheckpointError: missing or corrupt files, a format not in ``kinds``, weights that do
            not fit the architecture, or a checkpoint made for another robot.
    """
    path = Path(path)
    meta = read_checkpoint_meta(path, tuple(kinds), ())
    cls = kinds[meta["format"]]
    require_sections(path, meta, cls.SECTIONS)
    net = cls.network(path, meta)
    if robot is not None:
        check_robot(meta, robot, path, allow_changed_robot)
    load_weights(path, net)
    model = cls(net, meta, path)
    model.allow_changed_robot = bool(allow_changed_robot)
    return model
