"""`SVNet`: the multilayer perceptron that learns SV(c1, c2).

The paper's network takes the 2M numbers (c1, c2) and returns SV through k hidden ReLU
layers (k = 3, widths 1024, 512, 256). Options measured in ``docs/learning.md``:

``features``
    ``"pair"``: (c1, c2), the paper's input. ``"midpoint"``: (m, d, |d|) with
    m = (c1 + c2)/2 and d = c2 − c1, which puts the motion's extent in plain view.
    ``"trig"``: the midpoint features plus sin and cos of every revolute coordinate
    (``periodic``) at c1, c2 and m: the robot's geometry depends on its angles only through
    these, which a ReLU network otherwise has to approximate piece by piece.
    ``"path"``: the midpoint features plus the average along the straight motion of
    sin and cos of u(t) = k·c(t) for combinations k of the revolute coordinates (each one,
    each pair summed and subtracted, each run of three consecutive ones with all signs).
    Kinematics are sums of products of such sines and cosines, and SV accumulates them
    along the path; the averages have the closed form sin(k·m)·S and cos(k·m)·S with
    S = sinc(k·d / 2), symmetric in c1 and c2.
``invariant``
    coordinates that a common offset of c1 and c2 leaves SV unchanged for (the position of
    a free-flying body): their midpoint is left out, only d and |d| remain, so the network
    need not learn the invariance from data.
``symmetric``
    average the network over (c1, c2) and (c2, c1), so SV′(a, b) = SV′(b, a) exactly.
``target``
    ``"linear"``: the network's output is SV standardised; ``"log"``: it is log SV
    standardised, so squared error weighs relative error.

Inputs are normalised from the robot's bounds to [−1, 1]; there is no angle wrapping,
because the labels follow the linear interpolation of the raw coordinates.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np
import torch
from torch import nn

from ..errors import SVPlanningError
from . import packing

FEATURES = ("pair", "midpoint", "trig", "path")

#: Pairs whose features are built at once for large batches.
CHUNK = 2048

TARGETS = ("linear", "log")


@dataclass(frozen=True)
class Architecture:
    """The shape of an :class:`SVNet`; stored in every checkpoint.

    Attributes:
        dof: M, the robot's degrees of freedom.
        hidden: widths of the hidden layers (paper: 1024, 512, 256).
        features: ``"pair"`` or ``"midpoint"`` (see the module docstring).
        symmetric: average over both orders of the pair.
        target: ``"linear"`` or ``"log"``.
        periodic: indices of the revolute coordinates (for ``"trig"`` features).
        invariant: coordinates whose midpoint is left out of the features.
    """

    dof: int
    hidden: tuple[int, ...] = (1024, 512, 256)
    features: str = "pair"
    symmetric: bool = False
    target: str = "linear"
    periodic: tuple[int, ...] = ()
    invariant: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "hidden", tuple(int(h) for h in self.hidden))
        object.__setattr__(self, "periodic", tuple(int(i) for i in self.periodic))
        object.__setattr__(self, "invariant", tuple(int(i) for i in self.invariant))
        if any(not 0 <= i < self.dof for i in self.periodic + self.invariant):
            raise SVPlanningError(
                f"periodic {self.periodic} or invariant {self.invariant} outside 0..{self.dof - 1}"
            )
        if self.features not in FEATURES:
            raise SVPlanningError(f"features must be one of {FEATURES}, got {self.features!r}")
        if self.target not in TARGETS:
            raise SVPlanningError(f"target must be one of {TARGETS}, got {self.target!r}")
        if self.dof < 1 or any(h < 1 for h in self.hidden):
            raise SVPlanningError(f"bad architecture: dof={self.dof}, hidden={self.hidden}")

    @property
    def inputs(self) -> int:
        """Width of the first layer's input."""
        if self.features == "pair":
            return 2 * self.dof
        width = 3 * self.dof - len(self.invariant)
        if self.features == "trig":
            width += 6 * len(self.periodic)
        elif self.features == "path":
            width += 2 * len(self.combinations())
        return width

    def combinations(self) -> np.ndarray:
        """Integer combinations k of the revolute coordinates used by ``"path"``, (K, M)."""
        p = list(self.periodic)
        rows = []
        for i in p:
            rows.append({i: 1})
        for x, i in enumerate(p):
            for j in p[x + 1 :]:
                rows += [{i: 1, j: 1}, {i: 1, j: -1}]
        for x in range(len(p) - 2):
            i, j, k = p[x : x + 3]
            rows += [{i: 1, j: sj, k: sk} for sj in (1, -1) for sk in (1, -1)]
        out = np.zeros((len(rows), self.dof))
        for r, row in enumerate(rows):
            for i, v in row.items():
                out[r, i] = v
        return out

    @property
    def kept(self) -> list[int]:
        """Coordinates whose midpoint is a feature."""
        return [i for i in range(self.dof) if i not in self.invariant]

    def to_dict(self) -> dict:
        """JSON-ready form."""
        d = asdict(self)
        d["hidden"] = list(self.hidden)
        d["periodic"] = list(self.periodic)
        d["invariant"] = list(self.invariant)
        return d


@dataclass(frozen=True)
class Normalization:
    """Input bounds and target statistics, stored in every checkpoint.

    Attributes:
        lower: the robot's lower bounds (M,).
        upper: the robot's upper bounds (M,).
        target_mean: mean of the (log) target over the training set.
        target_std: its standard deviation.
    """

    lower: Sequence[float]
    upper: Sequence[float]
    target_mean: float
    target_std: float

    def to_dict(self) -> dict:
        """JSON-ready form."""
        return {
            "lower": [float(x) for x in self.lower],
            "upper": [float(x) for x in self.upper],
            "target_mean": float(self.target_mean),
            "target_std": float(self.target_std),
        }


class SVNet(nn.Module):
    """An MLP from a pair of configurations to its swept volume (m³).

    ``forward(q1, q2)`` takes raw configurations (batch, M) and returns SV′ (batch,);
    ``encode_target`` / ``decode`` map between m³ and the standardised training target.
    """

    def __init__(self, arch: Architecture, norm: Normalization):
        super().__init__()
        self.arch = arch
        self.norm = norm
        lower = torch.as_tensor(np.asarray(norm.lower, dtype=np.float32))
        upper = torch.as_tensor(np.asarray(norm.upper, dtype=np.float32))
        if lower.shape != (arch.dof,) or upper.shape != (arch.dof,):
            raise SVPlanningError(
                f"normalization bounds must have {arch.dof} entries, got {tuple(lower.shape)}"
            )
        self.register_buffer(
            "combos", torch.as_tensor(arch.combinations().T, dtype=torch.float32), persistent=False
        )
        self.register_buffer("centre", (upper + lower) / 2)
        self.register_buffer("half_range", (upper - lower) / 2)
        layers: list[nn.Module] = []
        width = arch.inputs
        for h in arch.hidden:
            layers += [nn.Linear(width, h), nn.ReLU()]
            width = h
        layers.append(nn.Linear(width, 1))
        self.mlp = nn.Sequential(*layers)

    def _features(self, a, b, q1, q2) -> torch.Tensor:
        if self.arch.features == "pair":
            return torch.cat([a, b], dim=-1)
        d = b - a
        parts = [((a + b) / 2)[:, self.arch.kept], d, d.abs()]
        if self.arch.features == "trig":
            p = list(self.arch.periodic)
            for q in (q1[:, p], q2[:, p], (q1[:, p] + q2[:, p]) / 2):
                parts += [torch.sin(q), torch.cos(q)]
        elif self.arch.features == "path":
            um = ((q1 + q2) / 2) @ self.combos
            damp = torch.sinc((q2 - q1) @ self.combos / (2 * torch.pi))
            parts += [torch.sin(um) * damp, torch.cos(um) * damp]
        return torch.cat(parts, dim=-1)

    def raw(self, q1: torch.Tensor, q2: torch.Tensor) -> torch.Tensor:
        """The standardised target the network predicts, (batch,)."""
        a = (q1 - self.centre) / self.half_range
        b = (q2 - self.centre) / self.half_range
        out = self.mlp(self._features(a, b, q1, q2)).squeeze(-1)
        if self.arch.symmetric:
            out = 0.5 * (out + self.mlp(self._features(b, a, q2, q1)).squeeze(-1))
        return out

    def decode(self, raw: torch.Tensor) -> torch.Tensor:
        """Standardised target -> SV in m³."""
        y = raw * self.norm.target_std + self.norm.target_mean
        return torch.exp(y) if self.arch.target == "log" else y

    def encode_target(self, sv: torch.Tensor) -> torch.Tensor:
        """SV in m³ -> the standardised target."""
        y = torch.log(sv) if self.arch.target == "log" else sv
        return (y - self.norm.target_mean) / self.norm.target_std

    def forward(self, q1: torch.Tensor, q2: torch.Tensor) -> torch.Tensor:
        """SV′(q1, q2) in m³, (batch,)."""
        return self.decode(self.raw(q1, q2))

    def parameter_count(self) -> int:
        """Number of trained parameters."""
        return sum(p.numel() for p in self.parameters())


def target_statistics(sv: np.ndarray, target: str) -> tuple[float, float]:
    """Mean and standard deviation of the (log) target over ``sv`` (m³)."""
    y = np.log(sv) if target == "log" else np.asarray(sv, dtype=np.float64)
    return float(y.mean()), float(y.std() or 1.0)


class NumpyMLP:
    """The same network evaluated with numpy: no dispatcher overhead for small batches.

    Built from a trained :class:`SVNet`. The input normalisation and the feature map are
    folded into the first layer, so a row of input is just ``[q1, q2]`` (pair features)
    or ``[q1, q2, |q2 − q1|]`` (midpoint features), and the two orders of a symmetric
    network go through the layers as one stacked batch.

    Arithmetic is float32 like the torch model's. The first layer's weights are float32;
    the later layers' weights are rounded to float16 once (:mod:`.packing`), and every batch
    size uses the rounded values (the C loop for a few rows reads them as float16, BLAS as
    float32). Half the bytes let a paper-size network's weights stay in a core's L2 cache, which
    makes a single pair several times faster; the rounding moves predictions of the
    pretrained networks by 0.002-0.008 % on average and 0.06 % at most
    (``python -m benchmarks.learning.inference_speed`` measures it), far below their error
    and the labels' own noise.
    """

    def __init__(self, net: SVNet):
        self.arch = net.arch
        self.packed = packing.pack_svnet(net)
        self.weights = self.packed.layers
        self._combos = self.arch.combinations().T
        # what the C loop needs to build trig and path features itself
        self._periodic = np.asarray(
            self.arch.periodic if self.arch.features == "trig" else (), dtype=np.int32
        )
        self._combos_c = np.ascontiguousarray(
            self.arch.combinations() if self.arch.features == "path" else np.zeros((0, 0))
        )
        p = self.packed
        self._c_weights = (p.dims, p.first_w, p.half_w, p.flat_b)
        self.target_mean = float(net.norm.target_mean)
        self.target_std = float(net.norm.target_std)
        self._large = p.parameters > packing.LARGE_NETWORK

    def _small_batch(self) -> int:
        """Up to how many pairs the C loop is faster than BLAS for this network."""
        if self._large:
            return min(packing.PAIRS_IN_C_LOOP, packing.PAIRS_IN_C_LOOP_LARGE)
        return packing.PAIRS_IN_C_LOOP

    @classmethod
    def from_net(cls, net: SVNet) -> NumpyMLP:
        """Copy the weights of ``net``."""
        return cls(net)

    def _rows(self, q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
        if self.arch.features == "pair":
            parts = [q1, q2]
        else:
            parts = [q1, q2, np.abs(q2 - q1)]
            if self.arch.features == "trig":
                p = list(self.arch.periodic)
                for q in (q1[:, p], q2[:, p], (q1[:, p] + q2[:, p]) / 2):
                    parts += [np.sin(q), np.cos(q)]
            elif self.arch.features == "path":
                um = ((q1 + q2) / 2) @ self._combos
                damp = np.sinc((q2 - q1) @ self._combos / (2 * np.pi))
                parts += [np.sin(um) * damp, np.cos(um) * damp]
        return np.concatenate(parts, axis=-1, dtype=np.float32)

    def _layers(self, x: np.ndarray) -> np.ndarray:
        n = len(x)
        out = np.empty(n, dtype=np.float32)
        if n <= 2 * self._small_batch():  # per-call overhead dominates: one C loop
            packing.native.forward(*self._c_weights, np.ascontiguousarray(x), out)
            return out
        rows = min(packing.PAIR_ROWS_PER_PASS, n)
        *hidden, (w_out, b_out) = self.weights
        buffers = [np.empty((rows, w.shape[1]), dtype=np.float32) for w, _ in hidden]
        for lo in range(0, n, rows):
            h = x[lo : lo + rows]
            for (w, b), buf in zip(hidden, buffers):
                y = buf[: len(h)]
                np.matmul(h, w, out=y)
                y += b
                np.maximum(y, 0.0, out=y)
                h = y
            np.matmul(h, w_out[:, 0], out=out[lo : lo + len(h)])
        out += b_out[0]
        return out

    def __call__(self, q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
        """SV′ in m³ for configurations (n, M); float64 result."""
        n = len(q1)
        if n <= self._small_batch():
            out = np.empty(n)
            packing.native.predict(
                *self._c_weights,
                np.ascontiguousarray(q1, dtype=np.float64),
                np.ascontiguousarray(q2, dtype=np.float64),
                FEATURES.index(self.arch.features), self._periodic, self._combos_c,
                self.arch.symmetric, self.arch.target == "log", self.target_mean,
                self.target_std, out,
            )  # fmt: skip
            return out
        raw = np.empty(n)
        # chunks keep each layer's activations in cache: 2.2x the throughput of one pass
        for lo in range(0, n, CHUNK):
            a, b = q1[lo : lo + CHUNK], q2[lo : lo + CHUNK]
            if self.arch.symmetric:  # the two orders of a pair side by side, as in the C loop
                m = len(a)
                x = np.stack([self._rows(a, b), self._rows(b, a)], axis=1).reshape(2 * m, -1)
                out = self._layers(x).reshape(m, 2).astype(np.float64)
                raw[lo : lo + m] = 0.5 * (out[:, 0] + out[:, 1])
            else:
                raw[lo : lo + len(a)] = self._layers(self._rows(a, b))
        y = raw * self.target_std + self.target_mean
        return np.exp(y) if self.arch.target == "log" else y
