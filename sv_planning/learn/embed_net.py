"""`EmbedNet`: the swept-volume embedding network, SV′ from per-state terms, in torch.

The pairwise :class:`~sv_planning.learn.model.SVNet` runs once per pair, so a nearest-neighbour
query over n stored states costs n network passes. The embedding network maps one
configuration to φ(q) = (e(q) ∈ ℝ^(d + 2K), u(q) ∈ ℝ^r, a(q) ≥ 0, G(q) ∈ ℝ^{C×M},
H(q) ∈ ℝ^{F×P}) and predicts

    SV′(q1, q2) = s · (a1 + a2 + √(‖e1 − e2‖² + ‖(G1 − G2) Δx‖² + (‖H1 Δp‖² + ‖H2 Δp‖²) / 2)
                       + ‖u1 − u2‖²),

with ``s`` a fixed scale (the median training label, m³), Δx the difference of the
normalised coordinates and Δp that of the shift-invariant ones (a free body's position);
e holds d learned numbers and, for robots with shift-invariant coordinates, K waves (below).
Every term is per state, a function of the difference of two stored vectors, or a product
of stored per-state matrices with the motion Δx, so a planner evaluates φ once when it adds
a state, and a query is one φ evaluation plus a pass over the stored rows
(what :class:`~sv_planning.planning.EmbeddingDistance` does). The form is symmetric in the
pair by construction, and SV′(q, q) = 2 s a(q), the volume of a motion that does not move
(about the robot's own volume).

The coupling terms (``coupling`` C rows of G, ``frame`` F rows of H; 0: none) carry what a
distance between per-state vectors cannot: how a turn of the body changes what a
translation sweeps. (G1 − G2) Δx is C bilinear forms of the two ends' difference, 0 for a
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

:mod:`~sv_planning.learn.embed_model` serves a trained network (numpy and C);
:mod:`~sv_planning.learn.embed_train` trains it.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
import torch
from torch import nn

from ..errors import SVPlanningError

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
    """φ(q) = (e(q), u(q), a(q), G(q), H(q)) and SV′ of the module docstring, in torch.

        SV′ = s (a1 + a2 + √(‖e1 − e2‖² + ‖(G1 − G2) Δx‖² + (‖H1 Δp‖² + ‖H2 Δp‖²) / 2)
                 + ‖u1 − u2‖²).

    The head's outputs are ``[e (d), a before its softplus, u (r), wave amplitudes (2K)]``;
    with K waves, e is [e (d), waves (2K)] (:attr:`EmbedArchitecture.fourier`). G (C × M,
    :attr:`EmbedArchitecture.coupling`) and H (F × P, :attr:`EmbedArchitecture.frame`) come
    from heads of their own; a network without them (C = F = 0) predicts
    s (a1 + a2 + ‖e1 − e2‖ + ‖u1 − u2‖²).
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
