"""What the served models share: the robot a checkpoint was made for, and input checks.

:class:`~sv_planning.learn.sv_model.SVModel` (the pairwise network) and
:class:`~sv_planning.learn.embed_model.EmbedModel` (the embedding) both serve a trained
torch network from its checkpoint's metadata; :class:`ServedModel` holds what they have in
common.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import torch

from ..errors import SVPlanningError
from ..robots import Robot, RobotSpec, robot_spec
from .checkpoint_io import check_robot, load_folder


class ServedModel:
    """A trained network with its checkpoint's metadata (a base of the served models).

    Subclasses set ``FORMAT`` (their checkpoints' format), ``SECTIONS`` (the JSON sections
    they need) and ``network(path, meta)`` (the untrained network the JSON describes).

    Attributes:
        net: the torch network.
        meta: the checkpoint's metadata.
        path: where it was loaded from (None when built in memory).
        robot_name: the robot it was made for.
        dof: its degrees of freedom.
        lower: its lower bounds (float64).
        upper: its upper bounds.
        allow_changed_robot: accept a robot whose files' hash alone differs (from ``load``).
    """

    FORMAT = ""
    SECTIONS: tuple[str, ...] = ()

    def __init__(self, net: torch.nn.Module, meta: dict, path: Path | None = None):
        self.net = net.eval()
        self.meta = meta
        self.path = path
        r = meta["robot"]
        self.robot_name: str = r["name"]
        self.dof: int = int(r["dof"])
        self.lower = np.asarray(r["lower"], dtype=np.float64)
        self.upper = np.asarray(r["upper"], dtype=np.float64)
        self.allow_changed_robot = False

    def __getstate__(self) -> dict:
        # what the model is built from: its packed weights (C objects among them) are
        # rebuilt on unpickling, as a load builds them
        return {"net": self.net, "meta": self.meta, "path": self.path,
                "allow_changed_robot": self.allow_changed_robot}  # fmt: skip

    def __setstate__(self, state: dict) -> None:
        self.__init__(state["net"], state["meta"], state["path"])
        self.allow_changed_robot = state["allow_changed_robot"]

    @classmethod
    def load(
        cls,
        path: str | os.PathLike,
        robot: Robot | None = None,
        allow_changed_robot: bool = False,
    ):
        """Load a checkpoint folder of this kind; with ``robot``, check it was made for it.

        Args:
            path: the checkpoint folder.
            robot: the robot to plan for; the checkpoint must have been made for it.
            allow_changed_robot: accept ``robot`` when only its files' content hash differs
                from the checkpoint's (the same name, joints and bounds: an edited URDF or
                mesh), with a warning; later checks of this model accept it too.

        Raises:
            CheckpointError: missing or corrupt files, a checkpoint of another kind, weights
                that do not match the architecture, or a checkpoint for another robot.
        """
        return load_folder(path, {cls.FORMAT: cls}, robot, allow_changed_robot)

    @property
    def robot_spec(self) -> RobotSpec | None:
        """The description of the robot the checkpoint was trained for (None if unrecorded)."""
        spec = self.meta["robot"].get("spec")
        return robot_spec(spec) if spec is not None else None

    def check_robot(self, robot: Robot, allow_changed_robot: bool = False) -> None:
        """Raise a :class:`CheckpointError` unless this model was made for ``robot``.

        ``allow_changed_robot`` (or the model's own, from :meth:`load`) accepts a robot
        whose files' hash alone differs; see
        :func:`~sv_planning.learn.checkpoint_io.check_robot`.
        """
        check_robot(self.meta, robot, self.path, allow_changed_robot or self.allow_changed_robot)

    def predict_torch(self, q1: torch.Tensor, q2: torch.Tensor) -> torch.Tensor:
        """SV′ with torch (any device the network was moved to), for batched GPU use."""
        with torch.no_grad():
            return self.net(q1, q2)

    @property
    def metrics(self) -> dict:
        """The evaluation results stored with the checkpoint."""
        return self.meta.get("metrics", {})


def as_batch(q, dof: int, what: str) -> np.ndarray:
    """``q`` as float64 configurations (n, dof), from (dof,) or (n, dof); finite, or raise.

    Raises:
        SVPlanningError: not numeric, the wrong shape, or NaN or infinite values; the message
            names ``what``.
    """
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
