"""`SVModel`: a trained pairwise SVNet, loaded from its checkpoint, to query.

``SVModel.load(path)`` checks the checkpoint's JSON against the weights before building
anything, and ``SVModel.load(path, robot=...)`` also checks it was made for that robot: its
name, dof, bounds, locked joints and the content hash of its files (``Robot.spec.sha256``,
recorded in the checkpoint's ``robot`` section; checkpoints that predate it are checked
without). A robot whose files changed since training (same name, other hash) is refused
unless ``allow_changed_robot=True`` (:func:`~sv_planning.learn.checkpoint_io.check_robot`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import SVPlanningError
from .checkpoint_io import META, CheckpointError
from .model import Architecture, Normalization, NumpyMLP, SVNet
from .served import ServedModel, as_batch

#: The format of a pairwise network's checkpoint (its JSON's ``format``).
FORMAT = "sv-planning-checkpoint/1"


class SVModel(ServedModel):
    """A trained swept-volume predictor: ``predict(Q1, Q2)`` returns SV′ in m³.

    Attributes:
        net: the torch network.
        meta: the checkpoint's metadata.
        path: where it was loaded from (None when built in memory).
    """

    FORMAT = FORMAT
    SECTIONS = ("robot", "architecture", "normalization", "label")

    def __init__(self, net: SVNet, meta: dict, path: Path | None = None):
        super().__init__(net, meta, path)
        self._numpy = NumpyMLP.from_net(net)

    def __repr__(self) -> str:
        hidden = "x".join(map(str, self.net.arch.hidden))
        return f"SVModel({self.robot_name!r}, dof={self.dof}, hidden={hidden})"

    @classmethod
    def network(cls, path: Path, meta: dict) -> SVNet:
        """The untrained :class:`SVNet` a checkpoint's JSON describes (its weights unread).

        Raises:
            CheckpointError: no valid architecture or normalisation, or one of another dof
                than the robot's.
        """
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
        return SVNet(arch, norm)

    def predict(self, q1, q2) -> np.ndarray:
        """SV′ in m³ for configurations (n, M) or (M,), as a float64 array (n,).

        Raises:
            SVPlanningError: wrong shapes or non-finite values.
        """
        a = as_batch(q1, self.dof, "q1")
        b = as_batch(q2, self.dof, "q2")
        if a.shape != b.shape:
            if len(a) == 1:
                a = np.broadcast_to(a, b.shape)
            elif len(b) == 1:
                b = np.broadcast_to(b, a.shape)
            else:
                raise SVPlanningError(f"q1 has {len(a)} rows and q2 {len(b)}; expected equal or 1")
        return self._numpy(a, b)
