"""A learned swept-volume embedding: SV′ from per-state terms and distances between vectors.

The pairwise :class:`~sv_planning.learn.model.SVNet` runs once per pair, so a nearest-neighbour
query over n stored states costs n network passes. The embedding network maps one
configuration to φ(q) = (e(q) ∈ ℝ^d, u(q) ∈ ℝ^r, a(q) ≥ 0, G(q) ∈ ℝ^{C×M}, H(q) ∈ ℝ^{F×P})
and predicts

    SV′(q1, q2) = s · (a1 + a2 + √(‖e1 − e2‖² + ‖(G1 − G2) Δx‖² + (‖H1 Δp‖² + ‖H2 Δp‖²) / 2)
                       + ‖u1 − u2‖²),

with ``s`` a fixed scale (the median training label, m³), Δx the difference of the
normalised coordinates and Δp that of the shift-invariant ones (a free body's position).
Every term is per state, a function of the difference of two stored vectors, or a product
of stored per-state matrices with the motion Δx, so a planner evaluates φ once when it adds
a state, and a query is one φ evaluation plus a pass over the stored rows
(what :class:`~sv_planning.planning.EmbeddingDistance` does). The form is symmetric in the
pair by construction, and SV′(q, q) = 2 s a(q), the volume of a motion that does not move
(about the robot's own volume).

The coupling terms (``coupling`` C rows of G, ``frame`` F rows of H; 0: none) carry what a
distance between per-state vectors cannot: how a turn of the body changes what a
translation sweeps. (G1 − G2) Δx is M bilinear forms of the two ends' difference, 0 for a
motion that does not move; H(q) Δp is the translation seen from each end's own frame. They
only add to the metric's square, so SV′ is never below its uncoupled terms and the
kd-tree's bound (:class:`~sv_planning.planning.EmbeddingIndex`) holds; the form is then no
metric (docs/learning.md, "A coupling term").

‖e1 − e2‖ is a true metric; the squared distance ‖u1 − u2‖² (``quad``, r = 0 leaves it out)
is not one: it grows faster than the sum of its parts along a line, as swept volumes do.
With only the metric, SV′ obeys the triangle inequality SV′(q1, q3) ≤ SV′(q1, q2) +
SV′(q2, q3) − SV′(q2, q2), which the labels break for motions a middle state sits beside, and
a metric that is additive along every straight line must be a linear map of q; the metric
alone underestimates long motions and overestimates short ones (docs/learning.md, "What
limits its accuracy"). Nearest-neighbour search through a kd-tree stays exact with both
terms (:class:`~sv_planning.planning.EmbeddingIndex` bounds what the tree leaves out).

Inputs are the pairwise network's per-state ones: every coordinate normalised from the
robot's bounds to [−1, 1], and sin and cos of every revolute coordinate. Coordinates that a
common offset leaves SV unchanged for (the position of a free-flying body, ``invariant``)
enter only through a linear map added to ``e`` and ``u``, so their differences depend on the
coordinates' difference alone and SV′ is exactly shift invariant; every other coordinate
feeds the MLP and the same linear map.

A linear map of the position gives every orientation the same response to a translation,
while a body's swept volume under a translation Δp grows with its extent across Δp, which
its orientation sets. So for such robots e also holds K waves (``fourier``): the MLP gives
each of K learned frequencies ω_k an amplitude pair, which is turned by the angle ω_k · p
(a rotation of the pair; p the invariant coordinates). Two waves' difference then depends on
the amplitudes, so on both orientations, and on ω_k · Δp alone: SV′ stays exactly shift
invariant and its response to Δp follows the orientation, at the scale 1/|ω_k| (the waves
are the Fourier coefficients of an orientation-dependent profile, as the body's occupancy
has; docs/learning.md, "Waves for a free body's position").

Training fits log SV′ to log SV by squared error (relative error, as the pairwise network's
log target), optionally with the pairwise recipe's ranking term on groups of motions that
share their start (:class:`~sv_planning.learn.train.RankingSet`). :func:`distil` labels extra
pairs with a pairwise network, which is cheap and batched, to augment the labeler's rows.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch
from torch import nn

from .._native import kernel
from ..errors import SVPlanningError
from ..robots import Robot
from .checkpoint import (
    CheckpointError,
    _as_batch,
    check_robot,
    load_weights,
    read_checkpoint_meta,
    write_checkpoint,
)

#: The small-batch MLP kernel (_mlp.c), in the best build for this CPU.
_mlp = kernel("sv_planning.learn._mlp")

FORMAT = "sv-planning-embed/1"
KIND = "embed"
WEIGHTS = "model.safetensors"
META = "checkpoint.json"

#: Up to this many states go through the C loop (``_mlp.forward_all``), more through BLAS.
SMALL_BATCH = 16
#: Rows per BLAS pass through the layers.
ROWS = 2048

#: Smooths ‖e1 − e2‖ at zero (in units of the scale ``s``), so its gradient stays finite.
EPS = 1e-4


@dataclass(frozen=True)
class EmbedArchitecture:
    """The shape of an :class:`EmbedNet`; stored in every checkpoint.

    Attributes:
        dof: M, the robot's degrees of freedom.
        hidden: widths of the hidden ReLU layers.
        dim: d, the length of e(q).
        periodic: indices of the revolute coordinates (sin and cos are inputs).
        invariant: coordinates that enter only through the linear map to ``e`` and ``u``
            (and the phases of the waves).
        quad: r, the length of u(q), whose squared distance joins SV′ (0: none).
        fourier: K, the waves that join e: for each frequency ω_k (learned, in radians per
            unit of the invariant coordinates p), an amplitude pair from the MLP turned by the
            angle ω_k · p (0: none; needs ``invariant``).
        coupling: C, the rows of G(q), a C × M matrix from the MLP: (G(q1) − G(q2)) Δx joins
            the metric's norm, Δx the difference of the normalised coordinates (0: none).
        frame: F, the rows of H(q), an F × P matrix from the MLP (P the invariant
            coordinates): H(q1) Δp and H(q2) Δp, the translation Δp seen from each end, join
            the metric's norm (0: none; needs ``invariant``).
    """

    dof: int
    hidden: tuple[int, ...] = (256, 256, 256)
    dim: int = 32
    periodic: tuple[int, ...] = ()
    invariant: tuple[int, ...] = ()
    quad: int = 0
    fourier: int = 0
    coupling: int = 0
    frame: int = 0

    def __post_init__(self) -> None:
        object.__setattr__(self, "hidden", tuple(int(h) for h in self.hidden))
        object.__setattr__(self, "periodic", tuple(int(i) for i in self.periodic))
        object.__setattr__(self, "invariant", tuple(int(i) for i in self.invariant))
        bad = self.dof < 1 or self.dim < 1 or not self.hidden or any(h < 1 for h in self.hidden)
        counts = (self.quad, self.fourier, self.coupling, self.frame)
        if bad or any(isinstance(v, bool) or not isinstance(v, int) or v < 0 for v in counts):
            raise SVPlanningError(
                f"bad embedding architecture: dof={self.dof}, hidden={self.hidden}, "
                f"dim={self.dim}, quad={self.quad!r}, fourier={self.fourier!r}, "
                f"coupling={self.coupling!r}, frame={self.frame!r}; expected positive sizes, at "
                "least one hidden layer and integers quad, fourier, coupling, frame >= 0"
            )
        if self.fourier and not self.invariant:
            raise SVPlanningError(
                f"fourier={self.fourier} needs shift-invariant coordinates (the waves' phases)"
            )
        if self.frame and not self.invariant:
            raise SVPlanningError(
                f"frame={self.frame} needs shift-invariant coordinates (the translation it sees)"
            )
        if any(not 0 <= i < self.dof for i in self.periodic + self.invariant):
            raise SVPlanningError(
                f"periodic {self.periodic} or invariant {self.invariant} outside 0..{self.dof - 1}"
            )

    @property
    def kept(self) -> list[int]:
        """Coordinates that feed the MLP (normalised, and sin/cos when revolute)."""
        return [i for i in range(self.dof) if i not in self.invariant]

    @property
    def trig(self) -> list[int]:
        """Revolute coordinates that feed the MLP through sin and cos."""
        return [i for i in self.periodic if i not in self.invariant]

    @property
    def inputs(self) -> int:
        """Width of the MLP's input."""
        return len(self.kept) + 2 * len(self.trig)

    @property
    def metric_dim(self) -> int:
        """Length of the vector whose distance is SV′'s metric part: e and the waves."""
        return self.dim + 2 * self.fourier

    @property
    def coupled_width(self) -> int:
        """Numbers of G(q) and H(q): C × M + F × P."""
        return self.coupling * self.dof + self.frame * len(self.invariant)

    def to_dict(self) -> dict:
        """JSON-ready form."""
        d = asdict(self)
        for k in ("hidden", "periodic", "invariant"):
            d[k] = list(d[k])
        return d


class EmbedNet(nn.Module):
    """φ(q) = (e(q), u(q), a(q)) and SV′ = s (a1 + a2 + ‖e1 − e2‖ + ‖u1 − u2‖²), in torch.

    The head's outputs are ``[e (d), a before its softplus, u (r), wave amplitudes (2K)]``;
    with K waves, e is [e (d), waves (2K)] (:attr:`EmbedArchitecture.fourier`).
    """

    def __init__(self, arch: EmbedArchitecture, lower, upper, scale: float):
        super().__init__()
        lower = torch.as_tensor(np.asarray(lower, dtype=np.float32))
        upper = torch.as_tensor(np.asarray(upper, dtype=np.float32))
        if lower.shape != (arch.dof,) or upper.shape != (arch.dof,) or not (upper > lower).all():
            raise SVPlanningError(
                f"bounds must be {arch.dof} lower < upper values, got {lower.tolist()} "
                f"and {upper.tolist()}"
            )
        if not (math.isfinite(scale) and scale > 0):
            raise SVPlanningError(f"scale must be a positive number of m³, got {scale!r}")
        self.arch = arch
        self.scale = float(scale)
        self.lower = lower.double().numpy()
        self.upper = upper.double().numpy()
        self.register_buffer("centre", (upper + lower) / 2)
        self.register_buffer("half_range", (upper - lower) / 2)
        layers: list[nn.Module] = []
        width = arch.inputs
        for h in arch.hidden:
            layers += [nn.Linear(width, h), nn.ReLU()]
            width = h
        self.body = nn.Sequential(*layers)
        # e, the pre-softplus a, u, the waves' amplitudes
        self.head = nn.Linear(width, arch.dim + 1 + arch.quad + 2 * arch.fourier)
        self.skip = nn.Linear(arch.dof, arch.dim + arch.quad, bias=False)
        if arch.fourier:
            self.omega = nn.Parameter(initial_frequencies(arch.fourier, len(arch.invariant)))
        if arch.coupling:  # G(q), C × M
            self.ghead = nn.Linear(width, arch.coupling * arch.dof)
        if arch.frame:  # H(q), F × P
            self.fhead = nn.Linear(width, arch.frame * len(arch.invariant))

    def features(self, q: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The MLP's input and the normalised configuration, for raw configurations (n, M)."""
        x = (q - self.centre) / self.half_range
        trig = self.arch.trig
        parts = [x[:, self.arch.kept]]
        if trig:
            parts += [torch.sin(q[:, trig]), torch.cos(q[:, trig])]
        return torch.cat(parts, dim=-1), x

    def embed(self, q: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """``(eu, a)``: [e, u] (n, d + 2K + r) and a (n,) for configurations (n, M)."""
        eu, a, _, _ = self.parts(q)
        return eu, a

    def parts(self, q: torch.Tensor):
        """``(eu, a, G, H)`` for configurations (n, M): G (n, C, M) and H (n, F, P) or None."""
        f, x = self.features(q)
        h = self.body(f)
        out = self.head(h)
        n = len(q)
        G = self.ghead(h).reshape(n, self.arch.coupling, -1) if self.arch.coupling else None
        H = self.fhead(h).reshape(n, self.arch.frame, -1) if self.arch.frame else None
        d, r, k = self.arch.dim, self.arch.quad, self.arch.fourier
        eu = torch.cat([out[:, :d], out[:, d + 1 : d + 1 + r]], 1) if r else out[:, :d]
        eu = eu + self.skip(x)
        if k:  # the amplitude pairs turned by ω·p: differences depend on Δp alone
            amp = out[:, d + 1 + r :].reshape(-1, k, 2)
            phase = q[:, list(self.arch.invariant)] @ self.omega.T
            c, s = torch.cos(phase), torch.sin(phase)
            wave = torch.stack(
                [amp[..., 0] * c - amp[..., 1] * s, amp[..., 0] * s + amp[..., 1] * c], -1
            )
            eu = torch.cat([eu[:, :d], wave.reshape(-1, 2 * k), eu[:, d:]], 1)
        return eu, nn.functional.softplus(out[:, d]), G, H

    def forward(self, q1: torch.Tensor, q2: torch.Tensor) -> torch.Tensor:
        """SV′(q1, q2) in m³, (batch,)."""
        eu1, a1, G1, H1 = self.parts(q1)
        eu2, a2, G2, H2 = self.parts(q2)
        diff = eu1 - eu2
        d = self.arch.metric_dim
        sq = (diff[:, :d] ** 2).sum(-1)
        if G1 is not None:  # ‖(G1 − G2) Δx‖², Δx normalised
            dx = ((q1 - q2) / self.half_range)[:, :, None]
            sq = sq + (((G1 - G2) @ dx) ** 2).sum((1, 2))
        if H1 is not None:  # (‖H1 Δp‖² + ‖H2 Δp‖²) / 2, Δp the raw invariant coordinates
            inv = list(self.arch.invariant)
            dp = (q1[:, inv] - q2[:, inv])[:, :, None]
            sq = sq + (((H1 @ dp) ** 2).sum((1, 2)) + ((H2 @ dp) ** 2).sum((1, 2))) / 2
        inner = a1 + a2 + torch.sqrt(sq + EPS**2)
        if self.arch.quad:
            inner = inner + (diff[:, d:] ** 2).sum(-1)
        return self.scale * inner

    # the pairwise recipe's ranking term asks for these two
    def raw(self, q1: torch.Tensor, q2: torch.Tensor) -> torch.Tensor:
        """Log SV′: the quantity the loss compares with log SV."""
        return torch.log(self.forward(q1, q2))

    def encode_target(self, sv: torch.Tensor) -> torch.Tensor:
        """Log SV, the training target of :meth:`raw`."""
        return torch.log(sv)

    def parameter_count(self) -> int:
        """Number of trained parameters."""
        return sum(p.numel() for p in self.parameters())


# ---------------------------------------------------------------------------- serving


class EmbedModel:
    """A trained embedding: ``embed(Q) -> (E, a)`` and ``predict(q1, q2)`` in numpy.

    Arithmetic is float32 like the torch network's; the input normalisation is folded into
    the first layer, so a state costs a few small matrix products.

    Attributes:
        net: the torch network.
        meta: the checkpoint's metadata.
        path: where it was loaded from (None when built in memory).
        dim: the length of the metric's part of a served row: d, plus 2K with K waves
            (:attr:`EmbedArchitecture.fourier`).
        quad: r, the length of u(q) (0: SV′ has no squared-distance term).
        coupling: C, the rows of G(q) (:attr:`EmbedArchitecture.coupling`; 0: none).
        frame: F, the rows of H(q) (:attr:`EmbedArchitecture.frame`; 0: none).
        coupled: the layout of G and H in a served row (:class:`Coupled`).
        scale: s, m³. The rows ``E`` of :meth:`embed` are [s e, √s u, G′, H′] and its ``a``
            is s a; with G′ = s G / half-range (per coordinate, so it acts on raw Δq) and
            H′ = s H / √2, SV′ in m³ is a1 + a2 + √(‖Δe‖² + ‖(G′1 − G′2) Δq‖² + ‖H′1 Δp‖² +
            ‖H′2 Δp‖²) + ‖Δu‖², e the first d columns (see :meth:`sv_rows`).
    """

    kind = KIND

    def __init__(self, net: EmbedNet, meta: dict, path: Path | None = None):
        self.net = net.eval()
        self.meta = meta
        self.path = path
        r = meta["robot"]
        self.robot_name: str = r["name"]
        self.dof: int = int(r["dof"])
        self.lower = np.asarray(r["lower"], dtype=np.float64)
        self.upper = np.asarray(r["upper"], dtype=np.float64)
        self.dim = net.arch.metric_dim
        self.quad = net.arch.quad
        self.coupling = net.arch.coupling
        self.frame = net.arch.frame
        self.scale = net.scale
        self._build(net)

    def _build(self, net: EmbedNet) -> None:
        arch = net.arch
        c = net.centre.double().numpy()
        r = net.half_range.double().numpy()
        lin = [m for m in net.body if isinstance(m, nn.Linear)]
        w = lambda m: m.weight.detach().double().numpy().T  # noqa: E731
        b = lambda m: m.bias.detach().double().numpy()  # noqa: E731
        # first layer on the raw row [q, sin q_trig, cos q_trig]: fold (q - c) / r in
        w1, b1 = w(lin[0]), b(lin[0])
        k = len(arch.kept)
        first = np.zeros((arch.dof + 2 * len(arch.trig), w1.shape[1]))
        first[arch.kept] = w1[:k] / r[arch.kept, None]
        first[arch.dof :] = w1[k:]
        bias = b1 - (c[arch.kept] / r[arch.kept]) @ w1[:k]
        s = self.scale
        d, rq, k = arch.dim, arch.quad, 2 * arch.fourier
        # the head's outputs reordered to [e, amplitudes, u, a]: E is then every output but
        # the last, once the amplitudes are turned into waves (_turn)
        order = list(range(d)) + list(range(d + 1 + rq, d + 1 + rq + k))
        order += list(range(d + 1, d + 1 + rq)) + [d]
        head_w, head_b = w(net.head)[:, order], b(net.head)[order]
        # G and H join the head's outputs before a: [s G / r (per column), s H / √2] so that
        # (G1 − G2) Δq and H Δp on raw coordinates give the served terms (see sv_rows)
        c_rows, f_rows, m = arch.coupling, arch.frame, arch.dof
        if c_rows:
            g_fold = np.tile(s / r, c_rows)
            head_w = np.concatenate([head_w[:, :-1], w(net.ghead) * g_fold, head_w[:, -1:]], 1)
            head_b = np.concatenate([head_b[:-1], b(net.ghead) * g_fold, head_b[-1:]])
        if f_rows:
            f_fold = s / math.sqrt(2.0)
            head_w = np.concatenate([head_w[:, :-1], w(net.fhead) * f_fold, head_w[:, -1:]], 1)
            head_b = np.concatenate([head_b[:-1], b(net.fhead) * f_fold, head_b[-1:]])
        # with them, zero outputs before a pad the head to a multiple of 16: whole vectors
        # in the C loop, no column left to a scalar tail
        pad = -head_w.shape[1] % 16 if c_rows or f_rows else 0
        if pad:
            head_w = np.concatenate(
                [head_w[:, :-1], np.zeros((len(head_w), pad)), head_w[:, -1:]], 1
            )
            head_b = np.concatenate([head_b[:-1], np.zeros(pad), head_b[-1:]])
        skip = net.skip.weight.detach().double().numpy().T  # (M, d + r)
        tail = np.zeros((m, arch.coupled_width + pad))
        skip = np.concatenate([skip[:, :d], np.zeros((m, k)), skip[:, d:], tail], 1)
        # E = [s e, s waves, √s u], e and u = head(h) + skip x with x = (q - c) / r: the
        # skip's constant joins the head's bias, its linear part is applied to q beside the
        # MLP (to e and u only: G, H and the pad have none, so _skip leaves them out)
        fold = np.concatenate([np.full(d + k, s), np.full(rq, math.sqrt(s))])
        fold = np.concatenate([fold, np.ones(arch.coupled_width + pad)])  # G, H: folded above
        served = (fold * skip / r[:, None])[:, : d + k + rq]
        self._skip = np.ascontiguousarray(served, dtype=np.float32)
        head_b = head_b.copy()
        head_b[:-1] -= (c / r) @ skip
        head_w = head_w.copy()  # the scales folded into the E columns (a: softplus first)
        head_w[:, :-1] *= fold
        head_b[:-1] *= fold
        # the weights after the first layer rounded to float16 once, as NumpyMLP does: the C
        # loop reads them as float16, BLAS reads the same values as float32
        hidden = [(w(m), b(m)) for m in lin[1:]] + [(head_w, head_b)]
        half = [np.ascontiguousarray(wi, dtype=np.float16) for wi, _ in hidden]
        self._layers = [(np.ascontiguousarray(first, dtype=np.float32), bias.astype(np.float32))]
        self._layers += [
            (h.astype(np.float32), bi.astype(np.float32)) for h, (_, bi) in zip(half, hidden)
        ]
        self._dims = np.array(
            [first.shape[0]] + [wi.shape[1] for wi, _ in self._layers], dtype=np.int32
        )
        self._first_w = self._layers[0][0].ravel()
        dtype = np.float16 if _mlp.weight_bytes == 2 else np.float32
        self._half_w = np.concatenate([h.ravel() for h in half]).astype(dtype)
        self._flat_b = np.concatenate([bi for _, bi in self._layers]).astype(np.float32)
        self._trig = np.asarray(arch.trig, dtype=np.intp)
        self._trig32 = np.asarray(arch.trig, dtype=np.int32)
        self._all_trig = list(arch.trig) == list(range(arch.dof))
        self._s = np.float32(s)
        self._scale = float(s)
        # the waves: E[:, d + 2j : d + 2j + 2] turned by ω_j · q[invariant]
        omega = net.omega.detach().numpy() if k else np.zeros((0, 0))
        self._omega = np.ascontiguousarray(omega, dtype=np.float32)
        self._inv = np.asarray(arch.invariant if k else (), dtype=np.intp)
        self._inv32 = self._inv.astype(np.int32)
        self._wave0 = d
        # the coupling terms' layout (empty without them)
        self.coupled = Coupled(c_rows, f_rows, m, tuple(arch.invariant) if f_rows else (), pad)
        self._frame32 = np.asarray(self.coupled.frame_coordinates, dtype=np.int32)
        self._gh_dtype = dtype  # G′ and H′: the later weights' type
        # embed_query's arguments that are the model's, in its order (built once: a
        # planner's query is a few microseconds of which attribute lookups would be one)
        self._query_model = (
            self._dims, self._first_w, self._half_w, self._flat_b, self._trig32, self._skip,
            self._scale, self.dim, self._omega, self._inv32, self._wave0, self.coupling,
            self.frame, self._frame32, self.coupled.pad,
        )  # fmt: skip

    def __repr__(self) -> str:
        arch = self.net.arch
        hidden = "x".join(map(str, arch.hidden))
        quad = f", quad={self.quad}" if self.quad else ""
        waves = f", fourier={arch.fourier}" if arch.fourier else ""
        waves += f", coupling={arch.coupling}" if arch.coupling else ""
        waves += f", frame={arch.frame}" if arch.frame else ""
        name = f"{self.robot_name!r}, dof={self.dof}"
        return f"EmbedModel({name}, hidden={hidden}, dim={arch.dim}{quad}{waves})"

    # -- φ
    def _phi(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(E, a) in m³ units, float32, for validated configurations (n, M)."""
        Qf = np.asarray(Q, dtype=np.float32)
        n, m, k = len(Qf), Qf.shape[1], len(self._trig)
        if k:
            x = np.empty((n, self._dims[0]), dtype=np.float32)
            x[:, :m] = Qf
            t = Qf if self._all_trig else Qf[:, self._trig]
            np.sin(t, out=x[:, m : m + k])
            np.cos(t, out=x[:, m + k :])
        else:
            x = np.ascontiguousarray(Qf)
        out = np.empty((n, self._dims[-1]), dtype=np.float32)
        if n <= SMALL_BATCH:  # per-call overhead dominates: the C loop
            _mlp.forward_all(self._dims, self._first_w, self._half_w, self._flat_b, x, out)
        else:
            for lo in range(0, n, ROWS):
                h = x[lo : lo + ROWS]
                for i, (w, b) in enumerate(self._layers):
                    h = h @ w
                    h += b
                    if i + 1 < len(self._layers):
                        np.maximum(h, 0.0, out=h)
                out[lo : lo + ROWS] = h
        E = out[:, :-1]
        E[:, : self.dim + self.quad] += Qf @ self._skip
        if self.coupled:  # G′ and H′ in the precision the C loop keeps them in
            w = self.dim + self.quad
            gh = E[:, w : w + self.coupled.matrices]
            gh[:] = gh.astype(self._gh_dtype)
        if len(self._omega):
            self._turn(E, Qf)
        if n <= 4:  # softplus of a few numbers: plain floats cost less than ufunc calls
            a = np.array([self.scale * _softplus(float(v)) for v in out[:, -1]], np.float32)
        else:
            a = np.logaddexp(np.float32(0.0), out[:, -1]) * self._s
        return E, a

    def _turn(self, E: np.ndarray, Qf: np.ndarray) -> None:
        """Turn E's amplitude pairs in place by the angles ω · q[invariant]: the waves."""
        phase = Qf[:, self._inv] @ self._omega.T
        c, s = np.cos(phase), np.sin(phase)
        k = len(self._omega)
        pairs = E[:, self._wave0 : self._wave0 + 2 * k]
        x, y = pairs[:, 0::2].copy(), pairs[:, 1::2].copy()
        pairs[:, 0::2] = x * c - y * s
        pairs[:, 1::2] = x * s + y * c

    def _query_cache(self, q, new, F, A, start: int, origin, out, nearest: bool = False,
                     blocks=None):  # fmt: skip
        """φ of the query state ``q`` (M,) and of ``new`` nodes (m, M), float64, one query: in C.

        The nodes are appended to a cache at rows ``start..``: ``F`` (cap / 8, stride, 8)
        float32 holds ``[E - origin, ‖E - origin‖², 1]`` (with a quadratic part, that for e
        and then for u), eight rows to a block, number by number
        (:class:`~sv_planning.planning.embedding.EmbeddingCache`), ``A`` (cap,) the
        a terms, ``origin`` (d + r,) is set from the first node when ``start`` is 0;
        ``blocks`` the coupling terms' rows, eight to a block: the states (cap / 8, M, 8)
        float32 and G′, H′ (cap / 8, :attr:`Coupled.matrices`, 8) in the weights' type
        (None without them); ``out`` (start + m,) float64 receives SV′ from the query to
        every cached row (see ``_mlp.c``'s ``embed_query`` and
        :class:`~sv_planning.planning.embedding.EmbeddingCache`). Returns None, or with
        ``nearest`` the index of the least of them (the first of equals; ``out`` is then
        empty: no distances are stored).
        """
        states, matrices = _NO_BLOCKS if blocks is None else blocks
        return _mlp.embed_query(
            *self._query_model, q, new, F, A, start, origin, out, nearest, states, matrices
        )

    def embed(self, Q) -> tuple[np.ndarray, np.ndarray]:
        """φ of configurations (n, M) or (M,): ``E`` (n, d + r + W) float32, ``a`` (n,) float32.

        Without coupling terms (W = 0), SV′(q1, q2) = a1 + a2 + ‖ΔE[:d]‖ + ‖ΔE[d:]‖² in m³,
        ΔE = E1 − E2 (:func:`sv_of`); with them, :meth:`sv_rows` gives SV′ from the rows and
        their configurations.

        Raises:
            SVPlanningError: wrong shapes or non-finite values.
        """
        E, a = self._phi(_as_batch(Q, self.dof, "Q"))
        return np.ascontiguousarray(E), np.ascontiguousarray(a)

    def predict(self, q1, q2) -> np.ndarray:
        """SV′ in m³ for configurations (n, M) or (M,), float64 (n,); one side may be one row."""
        a = _as_batch(q1, self.dof, "q1")
        b = _as_batch(q2, self.dof, "q2")
        if a.shape != b.shape and len(a) != 1 and len(b) != 1:
            raise SVPlanningError(f"q1 has {len(a)} rows and q2 {len(b)}; expected equal or 1")
        E1, a1 = self._phi(a)
        E2, a2 = self._phi(b)
        return self.sv_rows(E1, a1, a, E2, a2, b)

    def sv_rows(self, E1, a1, Q1, E2, a2, Q2) -> np.ndarray:
        """SV′ (n,) in m³, float64, from served rows and the configurations they are of.

        ``(E, a)`` of :meth:`embed` and ``Q`` at each end; one end may be a single row.
        a1 + a2 + √(‖Δe‖² + ‖(G′1 − G′2) Δq‖² + ‖H′1 Δp‖² + ‖H′2 Δp‖²) + ‖Δu‖²: with
        neither G nor H, :func:`sv_of` of the rows' difference.
        """
        E1, E2 = np.asarray(E1, np.float64), np.asarray(E2, np.float64)
        a = np.asarray(a1, np.float64) + a2
        if not (self.coupling or self.frame):
            return sv_of(E1 - E2, a, self.dim)
        d, w = self.dim, self.dim + self.quad
        diff = E1[:, :w] - E2[:, :w]
        sq = np.einsum("ij,ij->i", diff[:, :d], diff[:, :d])
        dq = np.asarray(Q1, np.float64) - np.asarray(Q2, np.float64)
        ends = self.coupled.split(E1[:, w:]) + self.coupled.split(E2[:, w:])
        out = a + np.sqrt(sq + self.coupled.terms(*ends, dq))
        if self.quad:
            out += np.einsum("ij,ij->i", diff[:, d:], diff[:, d:])
        return out

    def predict_torch(self, q1: torch.Tensor, q2: torch.Tensor) -> torch.Tensor:
        """SV′ with torch, on whatever device the network was moved to."""
        with torch.no_grad():
            return self.net(q1, q2)

    def check_robot(self, robot: Robot) -> None:
        """Raise :class:`CheckpointError` unless this model was made for ``robot``."""
        check_robot(self.meta, robot, self.path)

    @property
    def metrics(self) -> dict:
        """The evaluation results stored with the checkpoint."""
        return self.meta.get("metrics", {})

    @classmethod
    def load(
        cls, path: str | os.PathLike, robot: Robot | None = None, allow_changed_robot: bool = False
    ) -> EmbedModel:
        """Load an embedding checkpoint folder; with ``robot``, check it was made for it.

        ``allow_changed_robot`` accepts a robot whose files' hash alone differs from the
        recorded one (see :func:`~sv_planning.learn.checkpoint.check_robot`).

        Raises:
            CheckpointError: missing or corrupt files, weights that do not fit the
                architecture, a pairwise checkpoint, or one made for another robot.
        """
        path = Path(path)
        meta = read_meta(path)
        try:
            arch = EmbedArchitecture(
                **{**meta["architecture"], "hidden": tuple(meta["architecture"]["hidden"])}
            )
            r = meta["robot"]
            net = EmbedNet(arch, r["lower"], r["upper"], float(meta["scale"]))
        except (TypeError, KeyError, ValueError, SVPlanningError) as exc:
            raise CheckpointError(f"{path / META} describes no valid embedding: {exc}") from exc
        if int(r.get("dof", -1)) != arch.dof:
            raise CheckpointError(
                f"{path / META}: robot dof {r.get('dof')} and network dof {arch.dof} differ"
            )
        if robot is not None:
            check_robot(meta, robot, path, allow_changed_robot)
        load_weights(path, net)
        return cls(net, meta, path)


#: The waves' initial frequencies: magnitudes log-spaced over this range (radians per unit of
#: the invariant coordinates, so per metre for a position), directions drawn once from a
#: fixed seed; training moves them.
FREQUENCIES = (1.0, 30.0)


def initial_frequencies(k: int, p: int) -> torch.Tensor:
    """ω (k, p): the waves' starting frequencies (:data:`FREQUENCIES`)."""
    g = torch.Generator().manual_seed(0)
    direction = torch.randn(k, p, generator=g)
    direction /= direction.norm(dim=1, keepdim=True)
    lo, hi = FREQUENCIES
    return direction * torch.exp(torch.linspace(math.log(lo), math.log(hi), k))[:, None]


#: ``embed_query``'s coupling rows for a model without coupling terms.
_NO_BLOCKS = (np.zeros(0, dtype=np.float32),) * 2


@dataclass(frozen=True)
class Coupled:
    """Where G(q) and H(q) sit in a served row, and how a cache keeps them.

    A served row of :meth:`EmbedModel.embed` ends in ``rows × dof`` numbers of G′ (row by
    row), ``frame × P`` of H′ (P the ``frame_coordinates``) and ``pad`` zeros (which make
    the network's outputs whole vectors for the C loop). G′ and H′ are rounded to the
    precision of the network's later weights (float16 where the C loop reads float16,
    ``_mlp.weight_bytes``), so a cache can hold them in that type: per state its
    configuration q (float32) and its G′ and H′, from which (G′_q − G′_k)(q_q − q_k) and
    H′ (p_q − p_k) cost rows · dof + frame · P multiply-adds per stored row.
    """

    rows: int
    frame: int
    dof: int
    frame_coordinates: tuple[int, ...]
    pad: int = 0

    def __bool__(self) -> bool:
        return bool(self.rows or self.frame)

    @property
    def matrices(self) -> int:
        """Numbers of G′ and H′ in a served row."""
        return self.rows * self.dof + self.frame * len(self.frame_coordinates)

    @property
    def width(self) -> int:
        """Numbers of G′, H′ and the padding in a served row."""
        return self.matrices + self.pad

    def split(self, tail: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """G′ (n, rows, dof) and H′ (n, frame, P) from the last :attr:`width` columns."""
        n, g = len(tail), self.rows * self.dof
        G = tail[:, :g].reshape(n, self.rows, self.dof)
        H = tail[:, g : g + self.frame * len(self.frame_coordinates)]
        return G, H.reshape(n, self.frame, len(self.frame_coordinates))

    def terms(self, G1, H1, G2, H2, dq: np.ndarray) -> np.ndarray:
        """The coupling terms ‖(G′1 − G′2) Δq‖² + ‖H′1 Δp‖² + ‖H′2 Δp‖² (n,), in dq's type.

        G′ (n or 1, rows, dof) and H′ (n or 1, frame, P) of each end (:meth:`split`), dq
        (n, dof) the ends' difference; Δp its ``frame_coordinates``.
        """
        out = np.zeros(len(dq), dtype=dq.dtype)
        if self.rows:
            c = ((G1 - G2) @ dq[:, :, None])[..., 0]
            out += np.einsum("ij,ij->i", c, c)
        if self.frame:
            dp = dq[:, list(self.frame_coordinates), None]
            f1, f2 = (H1 @ dp)[..., 0], (H2 @ dp)[..., 0]
            out += np.einsum("ij,ij->i", f1, f1) + np.einsum("ij,ij->i", f2, f2)
        return out


def sv_of(diff: np.ndarray, a: np.ndarray, dim: int) -> np.ndarray:
    """SV′ from differences of embedded rows ``diff`` (n, d + r) and summed a terms (n,).

    ``a + ‖diff[:, :d]‖ + ‖diff[:, d:]‖²``: the embedding's form on served rows (m³).
    """
    e, u = diff[:, :dim], diff[:, dim:]
    out = a + np.sqrt(np.einsum("ij,ij->i", e, e))
    if u.shape[1]:
        out += np.einsum("ij,ij->i", u, u)
    return out


def _softplus(v: float) -> float:
    return v + math.log1p(math.exp(-v)) if v > 0 else math.log1p(math.exp(v))


def read_meta(path: Path) -> dict:
    """The JSON of an embedding checkpoint, checked for its format and sections."""
    return read_checkpoint_meta(path, FORMAT, ("robot", "architecture", "scale", "label"))


def save_embed_checkpoint(
    path: str | os.PathLike,
    net: EmbedNet,
    robot: dict,
    label: dict,
    dataset: dict | None = None,
    training: dict | None = None,
    metrics: dict | None = None,
) -> Path:
    """Write ``net`` and its metadata to the folder ``path`` (created if needed).

    Args:
        path: the checkpoint folder.
        net: the trained embedding network.
        robot: ``{"name", "dof", "lower", "upper", "joint_names"}``.
        label: the labels' settings, ``{"resolution", "steps", "labeler_version"}``.
        dataset: where the training data came from.
        training: the recipe (``recipe``: ``"embed"``) and its history summary.
        metrics: evaluation results.
    """
    meta = {
        "format": FORMAT,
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


# ---------------------------------------------------------------------------- training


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


@dataclass
class EmbedResult:
    """A trained embedding with its history and timing."""

    net: EmbedNet
    history: list[dict]
    seconds: float
    best_epoch: int
    train_rows: int
    val_rows: int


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
) -> EmbedResult:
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
        ranking: a :class:`~sv_planning.learn.train.RankingSet` for ``rank_weight > 0``.
        device: ``"cpu"``, ``"cuda"`` or None (CUDA when present).
        progress: a progress bar over epochs.
        log: called with each epoch's record (dict) if given.
        init: a trained network of the same architecture to start from (fine-tuning); its
            scale is kept.

    Returns:
        The network of the epoch with the lowest validation MRE, its history and timing.
    """
    from .train import _RankTerm, resolve_device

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
    if config.rank_weight < 0 or not math.isfinite(config.rank_weight):
        raise SVPlanningError(f"rank_weight must be >= 0, got {config.rank_weight}")
    if config.rank_weight > 0:
        if ranking is None:
            raise SVPlanningError("rank_weight > 0 needs a ranking set (groups of motions)")
        ranking.check(q1.shape[1])
    rng = np.random.default_rng(config.seed)
    torch.manual_seed(config.seed)
    order = rng.permutation(len(sv))
    n_val = int(round(config.val_fraction * len(sv)))
    val_idx, train_idx = order[:n_val], order[n_val:]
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
    A, B = t(tq1), t(tq2)
    target = torch.log(t(tsv.astype(np.float32)))
    vq1, vq2, vsv = t(q1[val_idx]), t(q2[val_idx]), t(sv[val_idx].astype(np.float32))
    # the pairwise recipe's term reads only the rank_* fields, which EmbedConfig shares
    rank_term = _RankTerm(ranking, net, config, t) if config.rank_weight > 0 else None
    opt = torch.optim.AdamW(net.parameters(), lr=config.lr, weight_decay=config.weight_decay)
    steps = math.ceil(len(target) / config.batch_size)
    total = steps * config.epochs
    warmup = max(1, int(0.02 * total))
    sched = torch.optim.lr_scheduler.LambdaLR(
        opt,
        lambda s: min(1.0, (s + 1) / warmup) * 0.5 * (1 + math.cos(math.pi * min(1.0, s / total))),
    )
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=config.epochs, unit="epoch", desc="train embed")
    history: list[dict] = []
    best = (math.inf, 0, None)
    start = time.perf_counter()
    for epoch in range(1, config.epochs + 1):
        net.train()
        gen = torch.Generator(device="cpu").manual_seed(config.seed * 1_000_003 + epoch)
        perm = torch.randperm(len(target), generator=gen).to(dev)
        running, rank_running = 0.0, 0.0
        for s in range(steps):
            idx = perm[s * config.batch_size : (s + 1) * config.batch_size]
            loss = nn.functional.mse_loss(net.raw(A[idx], B[idx]), target[idx])
            if rank_term is not None:
                rank_loss = rank_term(gen)
                rank_running += float(rank_loss.detach())
                loss = loss + config.rank_weight * rank_loss
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            sched.step()
            running += float(loss.detach()) * len(idx)
        if not math.isfinite(running):
            raise SVPlanningError(f"training diverged at epoch {epoch} (loss is not finite)")
        record = {"epoch": epoch, "train_loss": running / len(target), "lr": sched.get_last_lr()[0]}
        if rank_term is not None:
            record["rank_loss"] = rank_running / steps
        if n_val:
            net.eval()
            with torch.no_grad():
                pred = net(vq1, vq2)
                record["val_mre"] = float(((pred - vsv).abs() / vsv).mean())
            if record["val_mre"] < best[0]:
                best = (
                    record["val_mre"],
                    epoch,
                    {k: v.clone() for k, v in net.state_dict().items()},
                )
        history.append(record)
        if log is not None:
            log(record)
        if bar is not None:
            bar.update(1)
            bar.set_postfix({k: f"{v:.4g}" for k, v in record.items() if k != "epoch"})
    if bar is not None:
        bar.close()
    seconds = time.perf_counter() - start
    best_epoch = config.epochs
    if best[2] is not None:
        net.load_state_dict(best[2])
        best_epoch = best[1]
    net.eval()
    return EmbedResult(net.cpu(), history, seconds, best_epoch, len(target), n_val)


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
) -> tuple[EmbedResult, dict]:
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
        ranking: a :class:`~sv_planning.learn.train.RankingSet` for the ranking term.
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
    from ..robots import load_robot
    from .checkpoint import load_pretrained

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
        from .checkpoint import SVModel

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
        from .train import RankingSet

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
    path, result: EmbedResult, robot, dataset: dict, config: EmbedConfig, label: dict | None = None
) -> Path:
    """Write a :func:`fit_dataset` result as a checkpoint for ``robot`` (a :class:`Robot`)."""
    from ..sweep import LABELER_VERSION

    return save_embed_checkpoint(
        path,
        result.net,
        robot={
            "name": robot.name,
            "dof": robot.dof,
            "lower": [float(x) for x in robot.lower],
            "upper": [float(x) for x in robot.upper],
            "joint_names": list(robot.joint_names),
            # the robot's description and the hash of its files, as pairwise checkpoints
            **(
                {"spec": robot.spec.to_dict(), "sha256": robot.spec.sha256}
                if getattr(robot, "spec", None) is not None
                else {}
            ),
        },
        label=label or {"resolution": 0.025, "steps": 100, "labeler_version": LABELER_VERSION},
        dataset=dataset,
        training={
            "recipe": KIND,
            "config": config.to_dict(),
            "seconds": result.seconds,
            "best_epoch": result.best_epoch,
            "epochs_run": len(result.history),
            "train_rows": result.train_rows,
            "val_rows": result.val_rows,
            "history": result.history,
        },
    )
