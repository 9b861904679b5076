"""Checkpoints and `SVModel`: a trained SVNet you can load and query.

A checkpoint is a folder::

    model.safetensors    the weights (safetensors: tensors only, nothing to unpickle)
    checkpoint.json      robot, architecture, normalisation, label settings, dataset hash,
                         training recipe and evaluation metrics

``SVModel.load(path)`` checks the JSON against the weights before building anything, and
``SVModel.load(path, robot=...)`` also checks it was made for that robot: its name, dof,
bounds, locked joints and the content hash of its files (``Robot.spec.sha256``, recorded
in the checkpoint's ``robot`` section; checkpoints that predate it are checked without).
A robot whose files changed since training (same name, other hash) is refused unless
``allow_changed_robot=True``. Every problem raises :class:`CheckpointError`, a
:class:`SVPlanningError`.
"""

from __future__ import annotations

import importlib.resources
import json
import os
from pathlib import Path

import numpy as np
import torch
from safetensors import SafetensorError
from safetensors.torch import load_file, save_file

from .._warn import warn
from ..errors import SVPlanningError
from ..robots import Robot, RobotSpec, robot_spec
from .model import Architecture, Normalization, NumpyMLP, SVNet

FORMAT = "sv-planning-checkpoint/1"
WEIGHTS = "model.safetensors"
META = "checkpoint.json"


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


class CheckpointError(SVPlanningError):
    """A checkpoint that is missing, corrupt, or made for another robot."""


def save_checkpoint(
    path: str | os.PathLike,
    net: SVNet,
    robot: dict,
    label: dict,
    dataset: dict | None = None,
    training: dict | None = None,
    metrics: dict | None = None,
) -> Path:
    """Write ``net`` and its metadata to the folder ``path`` (created if needed).

    Args:
        path: the checkpoint folder.
        net: the trained network.
        robot: ``{"name", "dof", "lower", "upper", "joint_names"}``, and where known
            ``"spec"`` (``RobotSpec.to_dict()``) and ``"sha256"`` (its content hash), which
            :func:`check_robot` compares.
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


def save_metrics(path: str | os.PathLike, metrics: dict) -> None:
    """Replace the evaluation metrics stored in a checkpoint's JSON (atomically).

    The checkpoint may hold a pairwise network or an embedding.
    """
    from . import embed

    path = Path(path)
    try:
        meta = _read_meta(path)
    except CheckpointError:
        meta = embed.read_meta(path)
    meta["metrics"] = metrics
    tmp = path / f".{META}.tmp"
    tmp.write_text(json.dumps(meta, indent=1) + "\n")
    os.replace(tmp, path / META)


def _read_meta(path: Path) -> dict:
    return read_checkpoint_meta(path, FORMAT, ("robot", "architecture", "normalization", "label"))


def read_checkpoint_meta(path: Path, fmt: str, sections) -> dict:
    """The JSON of a checkpoint folder, checked for its format and its ``sections``."""
    meta_file = path / META
    if not meta_file.is_file():
        raise CheckpointError(f"{path} is not a checkpoint: {META} not found")
    try:
        meta = json.loads(meta_file.read_text())
    except (OSError, json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise CheckpointError(f"{meta_file} is not valid JSON: {exc}") from exc
    if not isinstance(meta, dict) or meta.get("format") != fmt:
        got = meta.get("format") if isinstance(meta, dict) else None
        raise CheckpointError(f"{meta_file} has format {got!r}, expected {fmt!r}")
    for key in sections:
        if key not in meta:
            raise CheckpointError(f"{meta_file} has no {key!r} section")
    return meta


def load_weights(path: Path, net: torch.nn.Module) -> None:
    """Load ``path``'s safetensors weights into ``net``: shapes checked, finite, no pickle."""
    weights = path / WEIGHTS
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


class SVModel:
    """A trained swept-volume predictor: ``predict(Q1, Q2)`` returns SV′ in m³.

    Attributes:
        net: the torch network.
        meta: the checkpoint's metadata.
        path: where it was loaded from (None when built in memory).
    """

    def __init__(self, net: SVNet, meta: dict, path: Path | None = None):
        self.net = net.eval()
        self.meta = meta
        self.path = path
        self._numpy = NumpyMLP.from_net(net)
        r = meta["robot"]
        self.robot_name: str = r["name"]
        self.dof: int = int(r["dof"])
        self.lower = np.asarray(r["lower"], dtype=np.float64)
        self.upper = np.asarray(r["upper"], dtype=np.float64)
        self.allow_changed_robot = False

    def __repr__(self) -> str:
        hidden = "x".join(map(str, self.net.arch.hidden))
        return f"SVModel({self.robot_name!r}, dof={self.dof}, hidden={hidden})"

    @property
    def robot_spec(self) -> RobotSpec | None:
        """The description of the robot the checkpoint was trained for (None if unrecorded)."""
        spec = self.meta["robot"].get("spec")
        return robot_spec(spec) if spec is not None else None

    @classmethod
    def load(
        cls,
        path: str | os.PathLike,
        robot: Robot | None = None,
        allow_changed_robot: bool = False,
    ) -> SVModel:
        """Load a checkpoint folder; with ``robot``, check it was made for that robot.

        Args:
            path: the checkpoint folder.
            robot: the robot to plan for; the checkpoint must have been made for it.
            allow_changed_robot: accept ``robot`` when only its files' content hash differs
                from the checkpoint's (the same name, joints and bounds: an edited URDF or
                mesh), with a warning; later checks of this model accept it too.

        Raises:
            CheckpointError: missing or corrupt files, weights that do not match the
                architecture, or a checkpoint for another robot.
        """
        path = Path(path)
        meta = _read_meta(path)
        try:
            arch = Architecture(
                **{**meta["architecture"], "hidden": tuple(meta["architecture"]["hidden"])}
            )
            norm = Normalization(**meta["normalization"])
        except (TypeError, KeyError, SVPlanningError) as exc:
            raise CheckpointError(f"{path / META} describes no valid network: {exc}") from exc
        r = meta["robot"]
        if int(r.get("dof", -1)) != arch.dof or len(r.get("lower", [])) != arch.dof:
            raise CheckpointError(
                f"{path / META}: robot dof {r.get('dof')} and network dof {arch.dof} differ"
            )
        if robot is not None:
            check_robot(meta, robot, path, allow_changed_robot)
        net = SVNet(arch, norm)
        load_weights(path, net)
        model = cls(net, meta, path)
        model.allow_changed_robot = bool(allow_changed_robot)
        return model

    def check_robot(self, robot: Robot, allow_changed_robot: bool = False) -> None:
        """Raise :class:`CheckpointError` unless this model was made for ``robot``.

        ``allow_changed_robot`` (or the model's own, from :meth:`load`) accepts a robot
        whose files' hash alone differs; see :func:`check_robot`.
        """
        check_robot(self.meta, robot, self.path, allow_changed_robot or self.allow_changed_robot)

    def predict(self, q1, q2) -> np.ndarray:
        """SV′ in m³ for configurations (n, M) or (M,), as a float64 array (n,).

        Raises:
            SVPlanningError: wrong shapes or non-finite values.
        """
        a = _as_batch(q1, self.dof, "q1")
        b = _as_batch(q2, self.dof, "q2")
        if a.shape != b.shape:
            if len(a) == 1:
                a = np.broadcast_to(a, b.shape)
            elif len(b) == 1:
                b = np.broadcast_to(b, a.shape)
            else:
                raise SVPlanningError(f"q1 has {len(a)} rows and q2 {len(b)}; expected equal or 1")
        return self._numpy(a, b)

    def predict_torch(self, q1: torch.Tensor, q2: torch.Tensor) -> torch.Tensor:
        """SV′ with torch (any device the network was moved to), for batched GPU use."""
        with torch.no_grad():
            return self.net(q1, q2)

    @property
    def metrics(self) -> dict:
        """The evaluation results stored with the checkpoint."""
        return self.meta.get("metrics", {})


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


def _as_batch(q, dof: int, what: str) -> np.ndarray:
    try:
        arr = np.asarray(q, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise SVPlanningError(f"{what} must be numeric") from exc
    if arr.ndim == 1:
        arr = arr[None]
    if arr.ndim != 2 or arr.shape[1] != dof:
        raise SVPlanningError(f"{what} must have shape ({dof},) or (n, {dof}), got {np.shape(q)}")
    if not np.isfinite(arr).all():
        raise SVPlanningError(f"{what} holds NaN or infinite values")
    return arr


def load_pretrained(
    robot: str | Robot, variant: str = "default", allow_changed_robot: bool = False
) -> SVModel:
    """The pretrained checkpoint shipped in ``models/`` for a built-in robot.

    Args:
        robot: ``"lshape"``, ``"iiwa14"`` or ``"panda"``, or the loaded robot.
        variant: ``"default"`` (paper-size network), ``"fast"`` (the small one),
            ``"fast1"`` (the small one evaluated in one order of the pair: half the cost),
            or ``"embed"`` (the swept-volume embedding: an
            :class:`~sv_planning.learn.embed.EmbedModel` instead of an :class:`SVModel`).
        allow_changed_robot: see :meth:`SVModel.load`.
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


def load_checkpoint(
    path: str | os.PathLike, robot: Robot | None = None, allow_changed_robot: bool = False
):
    """A pairwise :class:`SVModel` or an embedding, whichever the folder holds."""
    from . import embed

    if is_embedding_checkpoint(path):
        return embed.EmbedModel.load(path, robot, allow_changed_robot=allow_changed_robot)
    return SVModel.load(path, robot, allow_changed_robot=allow_changed_robot)  # or says why not


def is_embedding_checkpoint(path: str | os.PathLike) -> bool:
    """Whether the folder ``path`` holds an embedding checkpoint (by its metadata's format)."""
    from . import embed

    try:
        return json.loads((Path(path) / META).read_text()).get("format") == embed.FORMAT
    except (OSError, ValueError, AttributeError):
        return False
