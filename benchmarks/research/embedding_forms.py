"""What the embedding's accuracy is limited by: variants of its form, inputs and size.

    python -m benchmarks.research.embedding_forms [--robot panda] [--variants base,pow,...]
        [--rows 400000] [--epochs 8] [--data data] [--quick] [--json]

Each variant is trained exactly as ``sv-planning train --recipe embed --distil ROWS
--epochs E`` trains ``models/ROBOT/embed`` (the same distilled rows, seed, optimiser and
schedule; :func:`sv_planning.learn.embed_train.fit_dataset`) with one thing changed, then
evaluated on the held-out sets of ``benchmarks.embedding.metric`` (MRE on uniform and
short motions, recall@10 on the uniform and short groups, and the signed relative error of
the smallest and the largest tenth of the uniform labels), beside the pretrained ``fast``
pairwise network on the same rows. For a free body (the L-shape) each network is also
scored on pure translations (:class:`Translations`: 6 directions × 60 orientations at 0.25,
1 and 2 m, labeled by the labeler with each run): the R² over orientations of log SV′
against log SV, how much of the way the body's orientation sets a translation's sweep the
network follows; and on 2 000 turns between uniform orientations, in place and while
translating 1 m (R² of log SV′ over them); the shipped ``models/lshape/embed`` is scored
beside ``fast``. The variants:

The uncoupled form, ``base`` (the recipe with ``coupling`` and ``frame`` 0; the shipped
embeddings add the coupling terms that the ``turn-coupling`` variants found):
SV′ = s (a1 + a2 + ‖e1 − e2‖ + ‖u1 − u2‖²), e ∈ ℝ²⁴, u ∈ ℝ⁸;
for a robot with shift-invariant coordinates (the L-shape's position p) e also holds 16
waves, amplitude pairs from the MLP turned by the angles ω_k · p. Its variants:

- ``quad8-e32``: e in ℝ³² (and u in ℝ⁸).
- ``quad16-e16``: e in ℝ¹⁶, u in ℝ¹⁶.
- ``quad8-pow``: the whole sum to a learned power p.
- ``quad8-rank``: the ranking term from the start (weight 1, on 2 000 distilled groups of
  100 motions from one start, half uniform and half short).
- ``conformal``: the metric's part scaled by both ends, (b(q1) + b(q2)) / 2 ‖e1 − e2‖ with
  b ≥ 0 a further output of φ (one more multiply per stored state in a query); no waves.
- ``waves0``: no waves (the position enters e and u through the linear map alone).
- ``waves32``: 32 waves.
- ``waves-low``: the waves' initial frequencies from 0.1 rad/m (instead of 1) to 30 rad/m.
- ``quad8-multiscale``: the short motions' step scales as ``multiscale``'s (below).
- ``quad8-h512``: 512-512-512 hidden layers.
- ``quad8-nearest``: half the uniform motions replaced by the nearest ones of uniform
  candidates: from each start 20 uniform ends, the 2 the teacher gives the least SV′ kept
  (the motions a uniform group's ten nearest of 200 are).
- ``free-position``: a free body's position feeds the MLP like every other coordinate (no
  exact shift invariance, so no waves): φ may then answer a translation according to the
  orientation at any length, and learns the invariance from the data alone.
- ``uniform70``: 70 % of the distilled motions uniform instead of half (the rest short).
- ``waves-sum``: each wave's own distance summed, ‖Δe‖ + Σ_k ‖Δw_k‖ (a sum of norms, as a
  convex body's projected area sums its faces' terms), instead of one norm over e and the
  waves.
- ``body-frame``: the translation also measured in each end's own frame: the metric's norm
  over [Δe, L(q1) Δp / √2, L(q2) Δp / √2], with L(q) a 3 × 3 output of φ and Δp the
  difference of the invariant coordinates (a free body's position), so the response to a
  translation follows both end orientations at every length (no longer a metric between
  per-state vectors; a stored state would hold p, L(q) and L(q) p, 15 more numbers).
- ``body-frame-sum``: the same terms as a norm of their own, ‖Δe‖ + (‖L(q1) Δp‖ +
  ‖L(q2) Δp‖) / 2.
- ``body-frame-quad``: ``body-frame`` and the squared-distance part measured the same way,
  ‖Δu‖² + (‖N(q1) Δp‖² + ‖N(q2) Δp‖²) / 2, N(q) a second 3 × 3 output.
- ``body-frame-l1``: the translation's width as a zonotope's, the way a convex polytope's
  shadow sums its faces: ‖Δe‖ + (Σ_j |l_j(q1) · Δp| + Σ_j |l_j(q2) · Δp|) / 2 over 6 rows
  l_j(q) of a 6 × 3 output of φ.
- ``turn-coupling``: how a turn lies to the translation, (G(q1) − G(q2)) Δp with G(q) an
  8 × 3 output of φ, inside the metric's norm: 8 bilinear forms of the ends' differences,
  nonnegative and beside the uncoupled terms, so the kd-tree's bound holds; a stored state
  would hold G(q), G(q) p and p, 35 more numbers. For an arm Δp is the difference of every
  normalised coordinate and G(q) 8 × M: how one joint's motion lies to the others'.
- ``turn-coupling4``: ``turn-coupling`` with G(q) of 4 rows.
- ``turn-coupling-all``, ``turn-coupling-all-bf``: for a free body, Δp the difference of
  every normalised coordinate (its angles too, as for an arm), alone and beside
  ``body-frame``'s terms; ``turn-coupling-all4``: the first with G(q) of 4 rows.
- ``turn-coupling-bf``: ``body-frame`` with ``turn-coupling`` beside it.
- ``turn-coupling-bf16``: the same with G(q) 16 × 3.
- ``waves-long``: 8 more waves, long ones (|ω| from 0.3 rad/m, directions spread over the
  sphere), each amplitude pair divided by |ω_k|: for R1 = R2 a wave's difference is then
  2 |h_k(R)| |sin(ω_k · Δp / 2)| / |ω_k| ≈ |h_k(R)| |ω̂_k · Δp| over the whole workspace (|ω| Δp
  ≤ 1.6 rad), a response to translation that follows the orientation at every length, in
  one norm with e: still a metric between per-state vectors (the division folds into the
  head's weights, so such a network would be the uncoupled form with 24 waves).
- ``waves-long16``: 16 long waves.
- ``waves-quad``: the 16 waves in the squared-distance part instead of the metric's, with
  frequencies from 0.3 rad/m: ‖Δu‖² + Σ_k |h_k(R1) − h_k(R2) e^{iω_k·Δp}|², for one
  orientation 2 Σ_k |h_k(R)|² (1 − cos ω_k · Δp), which over frequencies of every scale can
  grow like |Δp| with a slope the orientation sets; a squared distance obeys no triangle
  inequality, so the bound a metric's response to translation is held to does not apply.
- ``waves-both``: the recipe's 16 waves in the metric and 16 more in the squared part
  (frequencies from 0.3 rad/m, amplitudes divided by √|ω|).
- ``quad-blocks2``, ``quad-blocks4``: the squared-distance part as the square of a sum of
  norms, (Σ_j ‖Δu_j‖)² over u split into 2 blocks of 4 or 4 of 2 (instead of ‖Δu‖², the
  sum of the blocks' squares): its cross terms 2 ‖Δu_i‖ ‖Δu_j‖ let a motion sweep more than
  the sum of what its parts sweep apart (a body that turns while it translates sweeps a
  tube as wide as its turning), which neither ‖·‖ (less than the sum) nor ‖·‖² (the sum)
  can; it is still at least ‖Δu‖², so the kd-tree's bound holds.

The metric-only form, ``metric``: SV′ = s (a1 + a2 + ‖e1 − e2‖), e ∈ ℝ³² (no u: a sum of
per-state terms and a true metric), and its variants:

- ``pow``: SV′ = s (a1 + a2 + ‖e1 − e2‖)^p, p learned (monotone in the metric's value, so
  every nearest-neighbour answer is the one of the inner sum).
- ``rational``: SV′ = s (a1 + a2 + f(‖e1 − e2‖)) with f(d) = d / (1 + d / c), c learned
  (concave and increasing from 0: f(‖·‖) is still a metric; long motions saturate).
- ``mixture``: f(d) = w0 d + Σ_k w_k c_k (1 − exp(−d / c_k)), w ≥ 0 learned, c_k fixed at
  0.25 … 8 (a richer concave f, also a metric).
- ``l1``: the ℓ1 distance Σ|e1 − e2| instead of the Euclidean one (a zonotope's norm, the
  form of a convex body's swept volume under small translations).
- ``fk``: the inputs gain each joint frame's position and its z and x axes from forward
  kinematics (arms only).
- ``dim64``: e in ℝ⁶⁴ instead of ℝ³².
- ``hidden512``: 512-512-512 hidden layers instead of 256-256-256 (3.8× the multiply-adds
  of φ, so of a planner's per-node cost).
- ``epochs2x``: twice the epochs.
- ``uniform80``: 80 % of the distilled motions uniform instead of half (the rest short).
- ``short80``: 80 % of them short.
- ``multiscale``: the short half's steps at a scale drawn per motion, log-uniform from 2 % to
  50 % of each range, instead of a fixed ±10 % (motions between short and uniform too).
- ``rank``: the ranking term from the start, as ``quad8-rank``.

Nothing here ships: the variants live in this script. ``--quick`` trains on 5 000 rows for
one epoch (20 ranking groups; a smoke run). On the project's 2-core VM a variant takes
1.5–3 minutes on one core (``hidden512`` about 7).
"""

from __future__ import annotations

import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import torch
from torch import nn

import sv_planning.learn.embed_net as embed_net
import sv_planning.learn.embed_train as embed
from benchmarks.common import (
    argument_parser,
    group_sets,
    group_size,
    held_out,
    markdown_head,
    print_json,
)
from benchmarks.embedding.metric import torch_predict
from sv_planning.learn.checkpoint import load_pretrained
from sv_planning.learn.metrics import (
    neighbour_recall,
    paired_recall,
    regression_metrics,
)
from sv_planning.robots import load_robot
from sv_planning.robots.kinematics import ChainKinematics

VARIANTS = (
    "base",
    "quad8-e32",
    "quad16-e16",
    "quad8-pow",
    "quad8-rank",
    "conformal",
    "waves0",
    "waves32",
    "waves-low",
    "quad8-multiscale",
    "waves-sum",
    "quad8-h512",
    "quad8-nearest",
    "free-position",
    "uniform70",
    "body-frame",
    "body-frame-sum",
    "body-frame-quad",
    "body-frame-l1",
    "turn-coupling",
    "turn-coupling4",
    "turn-coupling-all",
    "turn-coupling-all4",
    "turn-coupling-all-bf",
    "turn-coupling-bf",
    "turn-coupling-bf16",
    "waves-long",
    "waves-long16",
    "waves-quad",
    "waves-both",
    "quad-blocks2",
    "quad-blocks4",
    "metric",
    "pow",
    "rational",
    "mixture",
    "l1",
    "fk",
    "dim64",
    "hidden512",
    "epochs2x",
    "uniform80",
    "short80",
    "multiscale",
    "rank",
)
#: the variants of the uncoupled form (the rest, from ``metric`` on, have no squared-distance
#: term)
QUADRATIC = VARIANTS[: VARIANTS.index("metric")]
#: the variants for a free body (they measure its position), by their names' starts
FREE_BODY = ("body-frame", "turn-coupling-bf", "turn-coupling-all", "waves-long",
             "waves-quad", "waves-both")  # fmt: skip
#: waves-long: the long waves' starting frequency, rad/m
LONG_FREQUENCY = 0.3
#: the multiscale variant's range of step scales, as shares of each coordinate's range
MULTISCALE = (0.02, 0.5)
#: the recipe's own draw of distilled motions
RECIPE_DISTIL = embed.distil
#: the fixed scales of the mixture's saturating terms, in units of s
MIXTURE_SCALES = (0.25, 0.5, 1.0, 2.0, 4.0, 8.0)


def variant_net(variant: str, robot):
    """An :class:`~sv_planning.learn.embed_net.EmbedNet` subclass for ``variant``."""
    kin = ChainKinematics(robot.model) if variant == "fk" else None
    scales = torch.tensor(MIXTURE_SCALES)

    def fk_features(q: torch.Tensor) -> torch.Tensor:
        R, p = kin.joint_placements(q.detach().double().numpy())
        n = len(q)  # frames 0 (world) and 1 (the first joint's) do not move with q
        parts = [
            p[:, 2:].reshape(n, -1),
            R[:, 2:, :, 2].reshape(n, -1),
            R[:, 2:, :, 0].reshape(n, -1),
        ]
        return torch.as_tensor(np.concatenate(parts, 1), dtype=torch.float32)

    class Net(embed.EmbedNet):
        def __init__(self, arch, lower, upper, scale):
            super().__init__(arch, lower, upper, scale)
            if kin is not None:
                first = self.body[0]
                extra = fk_features(torch.zeros(1, arch.dof)).shape[1]
                self.body[0] = nn.Linear(first.in_features + extra, first.out_features)
            if variant in ("pow", "quad8-pow"):
                self.log_p = nn.Parameter(torch.tensor(0.0))
            if variant == "rational":
                self.log_c = nn.Parameter(torch.tensor(math.log(4.0)))
            if variant == "mixture":
                self.w = nn.Parameter(torch.full((len(MIXTURE_SCALES) + 1,), -2.0))
            if variant.startswith("turn-coupling"):  # G(q), 8 × 3
                # Δp: a free body's position; for an arm, every normalised coordinate
                every = not arch.invariant or variant.startswith("turn-coupling-all")
                self._coupled = list(range(arch.dof)) if every else list(arch.invariant)
                rows = {"turn-coupling4": 4, "turn-coupling-all4": 4, "turn-coupling-bf16": 16}
                rows = rows.get(variant, 8)
                self.ghead = nn.Linear(arch.hidden[-1], rows * len(self._coupled))
                self.body.register_forward_hook(lambda m, i, h: setattr(self, "_h", h))
            if variant.startswith("body-frame") or variant.endswith(("-bf", "-bf16")):
                rows = {"body-frame-quad": 18, "body-frame-l1": 18}.get(variant, 9)
                self.lhead = nn.Linear(arch.hidden[-1], rows)
                self.body.register_forward_hook(lambda m, i, h: setattr(self, "_h", h))
            if variant.startswith("waves-long") or variant == "waves-both":
                k = 8 if variant == "waves-long" else 16  # amplitudes of the extra waves, ω
                self.lwhead = nn.Linear(arch.hidden[-1], 2 * k)
                self.body.register_forward_hook(lambda m, i, h: setattr(self, "_h", h))
                g = torch.Generator().manual_seed(1)
                direction = torch.randn(k, len(arch.invariant), generator=g)
                direction /= direction.norm(dim=1, keepdim=True)
                if variant == "waves-both":  # log-spaced from LONG_FREQUENCY to 30 rad/m
                    scale = torch.exp(torch.linspace(math.log(LONG_FREQUENCY), math.log(30), k))
                    self.lomega = nn.Parameter(direction * scale[:, None])
                else:
                    self.lomega = nn.Parameter(LONG_FREQUENCY * direction)
            if variant == "conformal":
                self.bhead = nn.Linear(arch.hidden[-1], 1)
                nn.init.zeros_(self.bhead.weight)
                nn.init.constant_(self.bhead.bias, math.log(math.e - 1))  # softplus: 1

        def features(self, q):
            f, x = super().features(q)
            return (torch.cat([f, fk_features(q)], -1), x) if kin is not None else (f, x)

        def forward(self, q1, q2):
            if variant == "conformal":  # the metric's scale set by both ends: (b1 + b2) / 2
                (eu1, a1, b1), (eu2, a2, b2) = self._parts(q1), self._parts(q2)
                diff, d = eu1 - eu2, self.arch.dim
                metric = torch.sqrt((diff[:, :d] ** 2).sum(-1) + embed_net.EPS**2)
                quad = (diff[:, d:] ** 2).sum(-1)
                return self.scale * (a1 + a2 + (b1 + b2) / 2 * metric + quad)
            if variant == "waves-sum":
                (eu1, a1), (eu2, a2) = self.embed(q1), self.embed(q2)
                diff, d, k = eu1 - eu2, self.arch.dim, self.arch.fourier
                norm = lambda v: torch.sqrt((v**2).sum(-1) + embed_net.EPS**2)  # noqa: E731
                waves = norm(diff[:, d : d + 2 * k].reshape(-1, k, 2)).sum(-1)
                quad = (diff[:, d + 2 * k :] ** 2).sum(-1)
                return self.scale * (a1 + a2 + norm(diff[:, :d]) + waves + quad)
            if variant.startswith(("body-frame", "turn-coupling")):
                return self._body_frame(q1, q2)
            if variant == "waves-quad":  # [e | waves, u]: the waves in the squared part
                (eu1, a1), (eu2, a2) = self.embed(q1), self.embed(q2)
                diff, d = eu1 - eu2, self.arch.dim
                metric = torch.sqrt((diff[:, :d] ** 2).sum(-1) + embed_net.EPS**2)
                return self.scale * (a1 + a2 + metric + (diff[:, d:] ** 2).sum(-1))
            if variant.startswith("waves-long") or variant == "waves-both":
                (eu1, a1), (eu2, a2) = self._long(q1), self._long(q2)
                diff = eu1 - eu2
                d = self.arch.metric_dim  # waves-both: the extra waves join u
                if variant != "waves-both":
                    d += 2 * len(self.lomega)
                metric = torch.sqrt((diff[:, :d] ** 2).sum(-1) + embed_net.EPS**2)
                return self.scale * (a1 + a2 + metric + (diff[:, d:] ** 2).sum(-1))
            if variant.startswith("quad-blocks"):  # (Σ_j ‖Δu_j‖)²
                (eu1, a1), (eu2, a2) = self.embed(q1), self.embed(q2)
                diff, d = eu1 - eu2, self.arch.metric_dim
                metric = torch.sqrt((diff[:, :d] ** 2).sum(-1) + embed_net.EPS**2)
                blocks = diff[:, d:].reshape(len(q1), int(variant[-1]), -1)
                quad = torch.sqrt((blocks**2).sum(-1) + embed_net.EPS**2).sum(-1) ** 2
                return self.scale * (a1 + a2 + metric + quad)
            if variant in QUADRATIC:
                out = super().forward(q1, q2)
                if variant == "quad8-pow":
                    return self.scale * (out / self.scale) ** torch.exp(self.log_p)
                return out
            e1, a1 = self.embed(q1)
            e2, a2 = self.embed(q2)
            if variant == "l1":
                d = (e1 - e2).abs().sum(-1)
            else:
                d = torch.sqrt(((e1 - e2) ** 2).sum(-1) + embed_net.EPS**2)
            if variant == "rational":
                d = d / (1 + d / torch.exp(self.log_c))
            elif variant == "mixture":
                w = nn.functional.softplus(self.w)
                d = w[0] * d + (w[1:] * scales * (1 - torch.exp(-d[:, None] / scales))).sum(-1)
            inner = a1 + a2 + d
            if variant == "pow":
                return self.scale * inner ** torch.exp(self.log_p)
            return self.scale * inner

        def _body_frame(self, q1, q2):
            """The uncoupled form with terms of both ends and the motion: the translation Δp
            measured in each end's own frame, L(q1) Δp and L(q2) Δp, L a 3 × 3 output of φ
            (a stored state would hold 15 more numbers: p, L(q) and L(q) p); and, for the
            turn-coupling variants, (G(q1) − G(q2)) Δx."""
            inv = list(self.arch.invariant)
            dp = (q1[:, inv] - q2[:, inv])[:, :, None]
            if hasattr(self, "ghead") and len(self._coupled) != len(inv):
                # the turn coupling over every normalised coordinate (an arm's, or -all)
                dx = ((q1 - q2) / self.half_range)[:, :, None]
            else:
                dx = dp
            lhead = getattr(self, "lhead", None)
            ends = []
            for q in (q1, q2):
                eu, a = self.embed(q)
                m = lhead(self._h).reshape(len(q), -1, 3) if lhead is not None else None
                g = None
                if hasattr(self, "ghead"):
                    g = self.ghead(self._h).reshape(len(q), -1, len(self._coupled))
                ends.append((eu, a, m, g))
            (eu1, a1, m1, g1), (eu2, a2, m2, g2) = ends
            diff, d = eu1 - eu2, self.arch.metric_dim
            e2, quad = (diff[:, :d] ** 2).sum(-1), (diff[:, d:] ** 2).sum(-1)
            if variant.startswith("turn-coupling"):  # ‖[Δe, (G1 − G2) Δx, (L1, L2 Δp / √2)]‖
                sq = e2 + (((g1 - g2) @ dx) ** 2).sum((1, 2))
                if m1 is not None:
                    sq = sq + (((m1 @ dp) ** 2).sum((1, 2)) + ((m2 @ dp) ** 2).sum((1, 2))) / 2
                return self.scale * (a1 + a2 + torch.sqrt(sq + embed_net.EPS**2) + quad)
            if variant == "body-frame-l1":  # a zonotope's width: Σ_j |l_j(q) · Δp| at each end
                metric = torch.sqrt(e2 + embed_net.EPS**2)
                width = ((m1 @ dp).abs().sum((1, 2)) + (m2 @ dp).abs().sum((1, 2))) / 2
                return self.scale * (a1 + a2 + metric + width + quad)
            t1, t2 = ((m1 @ dp)[..., 0] ** 2, (m2 @ dp)[..., 0] ** 2)  # (L Δp, N Δp)²
            if variant == "body-frame-quad":  # N(q) Δp joins the squared-distance part
                quad = quad + (t1[:, 3:].sum(-1) + t2[:, 3:].sum(-1)) / 2
            t1, t2 = t1[:, :3].sum(-1), t2[:, :3].sum(-1)
            if variant != "body-frame-sum":  # inside the one norm: ‖[Δe, L1 Δp / √2, L2 Δp / √2]‖
                metric = torch.sqrt(e2 + (t1 + t2) / 2 + embed_net.EPS**2)
            else:  # a norm of its own: ‖Δe‖ + (‖L1 Δp‖ + ‖L2 Δp‖) / 2
                root = lambda v: torch.sqrt(v + embed_net.EPS**2)  # noqa: E731
                metric = root(e2) + (root(t1) + root(t2)) / 2
            return self.scale * (a1 + a2 + metric + quad)

        def _long(self, q):
            """[e, waves, extra waves, u] and a: the extra waves' amplitudes divided by |ω|
            (waves-both: by √|ω|)."""
            eu, a = self.embed(q)
            amp = self.lwhead(self._h).reshape(len(q), -1, 2)
            size = self.lomega.norm(dim=1)[None, :, None]
            amp = amp / (size.sqrt() if variant == "waves-both" else size)
            phase = q[:, list(self.arch.invariant)] @ self.lomega.T
            c, s = torch.cos(phase), torch.sin(phase)
            wave = torch.stack(
                [amp[..., 0] * c - amp[..., 1] * s, amp[..., 0] * s + amp[..., 1] * c], -1
            )
            d = self.arch.metric_dim
            return torch.cat([eu[:, :d], wave.reshape(len(q), -1), eu[:, d:]], 1), a

        def _parts(self, q):
            f, x = self.features(q)
            h = self.body(f)
            out, d = self.head(h), self.arch.dim
            eu = torch.cat([out[:, :d], out[:, d + 1 :]], 1) + self.skip(x)
            b = nn.functional.softplus(self.bhead(h)[:, 0])
            return eu, nn.functional.softplus(out[:, d]), b

        def learned(self) -> dict:
            if variant in ("pow", "quad8-pow"):
                return {"p": torch.exp(self.log_p).item()}
            if variant == "rational":
                return {"c": torch.exp(self.log_c).item()}
            if variant == "mixture":
                return {"w": [round(v, 4) for v in nn.functional.softplus(self.w).tolist()]}
            return {}

    return Net


def _multiscale_distil(teacher, n, rng, local_fraction=0.3, local_scale=0.1, group_size=1):
    """:func:`~sv_planning.learn.embed_train.distil` with each short motion's step scale drawn
    log-uniform from :data:`MULTISCALE` (``local_scale`` is ignored)."""
    if group_size != 1:  # the ranking set's groups keep the recipe's motions
        return RECIPE_DISTIL(teacher, n, rng, local_fraction, local_scale, group_size)
    lower, upper = teacher.lower, teacher.upper
    q1 = rng.uniform(lower, upper, size=(n, len(lower)))
    far = rng.uniform(lower, upper, size=(n, len(lower)))
    scale = np.exp(rng.uniform(*np.log(MULTISCALE), size=(n, 1)))
    near = np.clip(q1 + rng.uniform(-1, 1, size=q1.shape) * scale * (upper - lower), lower, upper)
    q2 = np.where((rng.random(n) < local_fraction)[:, None], near, far)
    return q1, q2, np.maximum(teacher.predict(q1, q2), 1e-9)


#: quad8-nearest: uniform candidates per start, and how many of the nearest are kept
NEAREST = (20, 2)


def _nearest_distil(teacher, n, rng, local_fraction=0.3, local_scale=0.1, group_size=1):
    """:func:`~sv_planning.learn.embed_train.distil` with half its uniform motions the nearest
    of :data:`NEAREST` uniform candidates from their start."""
    if group_size != 1:
        return RECIPE_DISTIL(teacher, n, rng, local_fraction, local_scale, group_size)
    per, keep = NEAREST
    starts = (n - int(round(local_fraction * n))) // 2 // keep
    q1, q2, sv = RECIPE_DISTIL(teacher, n - starts * keep, rng, local_fraction, local_scale)
    lower, upper = teacher.lower, teacher.upper
    a = np.repeat(rng.uniform(lower, upper, size=(starts, len(lower))), per, axis=0)
    b = rng.uniform(lower, upper, size=a.shape)
    v = np.maximum(teacher.predict(a, b), 1e-9).reshape(starts, per)
    best = np.argsort(v, axis=1)[:, :keep] + np.arange(starts)[:, None] * per
    best = best.ravel()
    return (np.concatenate([q1, a[best]]), np.concatenate([q2, b[best]]),
            np.concatenate([sv, v.ravel()[best]]))  # fmt: skip


def config_for(variant: str, epochs: int) -> embed.EmbedConfig:
    """The recipe without its coupling terms (coupling and frame 0: the form the variants
    change) with the variant's form, size or epochs."""
    if variant in QUADRATIC:
        sizes = {"quad8-e32": (32, 8), "quad16-e16": (16, 16)}.get(variant, (24, 8))
        rank = 1.0 if variant == "quad8-rank" else 0.0
        waves = {"waves0": 0, "waves32": 32, "conformal": 0}.get(variant, embed.EMBED.fourier)
        hidden = (512, 512, 512) if variant == "quad8-h512" else embed.EMBED.hidden
        return embed.EmbedConfig(
            epochs=epochs, dim=sizes[0], quad=sizes[1], fourier=waves, rank_weight=rank,
            hidden=hidden, coupling=0, frame=0,
        )  # fmt: skip
    metric = {"epochs": epochs, "dim": 32, "quad": 0, "fourier": 0, "coupling": 0, "frame": 0}
    if variant == "dim64":
        metric["dim"] = 64
    if variant == "hidden512":
        metric["hidden"] = (512, 512, 512)
    if variant == "epochs2x":
        metric["epochs"] = 2 * epochs
    if variant == "rank":
        metric["rank_weight"] = 1.0
    return embed.EmbedConfig(**metric)


#: the translation probe: lengths (m), directions and orientations per length
TRANSLATION_LENGTHS = (0.25, 1.0, 2.0)
TRANSLATION_GRID = (6, 60)


#: the turning probe: translation lengths (m) of motions that also turn, and their number
TURN_LENGTHS = (0.0, 1.0)
TURN_PAIRS = 2000


class Translations:
    """Pure translations of a free body, each orientation along each direction and length;
    and motions that turn between two uniform orientations while they translate.

    The translations' labels vary with the orientation (the body's extent across the
    direction of motion); ``response`` measures how much of that variation, in log SV, a
    model follows: R² over the orientations within each (direction, length), pooled per
    length. For the turning motions (in place, and with a translation of each of
    :data:`TURN_LENGTHS` in a uniform direction), the R² of log SV′ over all of them.
    """

    def __init__(self, robot_name: str, seed: int = 0, turn_pairs: int = TURN_PAIRS):
        from sv_planning import SweptVolumeLabeler

        robot = load_robot(robot_name)
        labeler = SweptVolumeLabeler(robot)
        inv = list(robot.shift_invariant)
        rest = [i for i in range(robot.dof) if i not in inv]
        rng = np.random.default_rng(seed)
        n_dir, n_or = TRANSLATION_GRID
        dirs = rng.normal(size=(n_dir, len(inv)))
        dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
        pose = rng.uniform(robot.lower[rest], robot.upper[rest], (n_or, len(rest)))
        self.sets = {}
        for length in TRANSLATION_LENGTHS:
            q1 = np.zeros((n_dir, n_or, robot.dof))
            q1[..., rest] = pose[None]
            q2 = q1.copy()
            q1[..., inv] = -length / 2 * dirs[:, None]
            q2[..., inv] = length / 2 * dirs[:, None]
            q1, q2 = q1.reshape(-1, robot.dof), q2.reshape(-1, robot.dof)
            self.sets[length] = (q1, q2, labeler.volumes(q1, q2))
        self.turns = {}
        for length in TURN_LENGTHS:
            q1, q2 = np.zeros((2, turn_pairs, robot.dof))
            way = rng.normal(size=(turn_pairs, len(inv)))
            way *= length / 2 / np.linalg.norm(way, axis=1, keepdims=True)
            q1[:, inv], q2[:, inv] = -way, way
            for q in (q1, q2):
                q[:, rest] = rng.uniform(
                    robot.lower[rest], robot.upper[rest], (turn_pairs, len(rest))
                )
            self.turns[length] = (q1, q2, labeler.volumes(q1, q2))

    def response(self, predict) -> dict:
        """R² of log SV′ against log SV over orientations, per length, and the labels' spread."""
        out = {}
        for length, (q1, q2, sv) in self.sets.items():
            shape = TRANSLATION_GRID
            y = np.log(sv).reshape(shape)
            p = np.log(np.maximum(predict(q1, q2), 1e-12)).reshape(shape)
            y, p = y - y.mean(1, keepdims=True), p - p.mean(1, keepdims=True)
            out[f"translation {length} m R2"] = float(1 - ((y - p) ** 2).sum() / (y**2).sum())
            out[f"translation {length} m spread"] = float(y.std())
            out[f"translation {length} m spread model"] = float(p.std())
        for length, (q1, q2, sv) in self.turns.items():
            y, p = np.log(sv), np.log(np.maximum(predict(q1, q2), 1e-12))
            out[f"turn {length} m R2"] = float(
                1 - ((y - p) ** 2).sum() / ((y - y.mean()) ** 2).sum()
            )
        return out


def evaluate(
    predict, data: dict, translations: Translations | None = None, baseline: dict | None = None
) -> dict:
    """MRE on the motion sets and recall@10 on the group sets of ``data``.

    With ``translations``, also its :meth:`Translations.response`; with ``baseline`` (the
    ``fast`` network's predictions on each group set), ``"NAME vs fast"``: the paired
    difference of the two recalls and its 95 % interval
    (:func:`~sv_planning.learn.metrics.paired_recall`).
    """
    out = translations.response(predict) if translations is not None else {}
    for name, ds in data.items():
        pred = predict(ds.q1, ds.q2)
        group = group_size(ds)
        if group > 1:
            out[name] = neighbour_recall(ds.sv, pred, group)
            if baseline is not None:
                paired = paired_recall(ds.sv, pred, baseline[name], group)
                out[f"{name} vs fast"] = [paired[k] for k in ("difference", "low", "high")]
        else:
            out[name] = regression_metrics(ds.sv, pred)["mre"]
            # the signed relative error of the smallest and the largest tenth of the labels
            low, high = np.quantile(ds.sv, [0.1, 0.9])
            rel = (pred - ds.sv) / ds.sv
            out[f"{name} bias low"] = float(rel[ds.sv <= low].mean())
            out[f"{name} bias high"] = float(rel[ds.sv >= high].mean())
    return out


def train_variant(
    variant: str,
    robot_name: str,
    rows: int,
    epochs: int,
    data: dict,
    groups: int = 2000,
    translations: Translations | None = None,
    baseline: dict | None = None,
) -> dict:
    """Train ``variant`` on ``rows`` distilled motions and evaluate it on ``data``.

    ``groups``: the ranking set's groups of 100 for the ``rank`` variant; ``translations``:
    the free body's translation probe, if any.
    """
    robot = load_robot(robot_name)
    original, original_distil = embed.EmbedNet, embed.distil
    original_frequencies = embed_net.FREQUENCIES
    original_train = embed.train_embed
    if variant == "free-position":  # the position as an input like the rest: no invariance
        embed.train_embed = lambda *a, **kw: original_train(*a, **{**kw, "invariant": ()})
    embed.EmbedNet = variant_net(variant, robot)  # train_embed builds the module's EmbedNet
    if variant.endswith("multiscale"):
        embed.distil = _multiscale_distil
    if variant == "quad8-nearest":
        embed.distil = _nearest_distil
    if variant == "waves-low":
        embed_net.FREQUENCIES = (0.1, original_frequencies[1])
    if variant == "waves-quad":
        embed_net.FREQUENCIES = (LONG_FREQUENCY, original_frequencies[1])
    try:
        config = config_for(variant, epochs)
        result, _ = embed.fit_dataset(
            None, config, distil_rows=rows, robot=robot_name, progress=False,
            distil_local_fraction={"uniform80": 0.2, "short80": 0.8, "uniform70": 0.3}.get(
                variant, 0.5),
            distil_groups=groups if variant in ("rank", "quad8-rank") else 0,
        )  # fmt: skip
    finally:
        embed.EmbedNet, embed.distil = original, original_distil
        embed_net.FREQUENCIES = original_frequencies
        embed.train_embed = original_train
    net = result.net.eval()
    predict = torch_predict(net)
    hidden = config.hidden
    macs = net.body[0].in_features * hidden[0]
    macs += sum(a * b for a, b in zip(hidden, hidden[1:]))
    macs += hidden[-1] * net.head.out_features
    for extra in ("lhead", "lwhead", "bhead", "ghead"):
        if hasattr(net, extra):
            macs += hidden[-1] * getattr(net, extra).out_features
    return {"seconds": round(result.seconds, 1), "phi_macs": macs, **net.learned(),
            **evaluate(predict, data, translations, baseline)}  # fmt: skip


def main() -> None:
    p = argument_parser(__doc__, quick="5 000 rows, one epoch, small sets")
    p.add_argument("--robot", default="panda")
    p.add_argument("--variants", default=",".join(VARIANTS))
    p.add_argument("--rows", type=int, default=400_000, help="distilled training motions")
    p.add_argument("--epochs", type=int, default=8)
    p.add_argument("--data", default="data", help="folder of the held-out sets")
    args = p.parse_args()
    variants = [v for v in args.variants.split(",") if v]
    unknown = sorted(set(variants) - set(VARIANTS))
    if unknown:
        p.error(f"unknown variants {unknown}; known: {', '.join(VARIANTS)}")
    if "fk" in variants and args.robot == "lshape":
        p.error("the fk variant is for the arms (the L-shape's configuration is its pose)")
    free_body = len(load_robot(args.robot).shift_invariant) == 3
    needs_body = [v for v in variants if v.startswith(FREE_BODY)]
    if needs_body and not free_body:
        p.error(f"{', '.join(needs_body)}: for a free body (a position to measure)")
    torch.set_num_threads(1)
    rows, epochs = (5000, 1) if args.quick else (args.rows, args.epochs)
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) if args.quick else Path(args.data)
        data = held_out(args.robot, root, label=args.quick, quick=args.quick)
        if not data:
            p.error(f"no held-out sets under {root / args.robot}")
        fast = load_pretrained(args.robot, "fast")
        baseline = {n: fast.predict(ds.q1, ds.q2) for n, ds in group_sets(data).items()}
        pairs = 200 if args.quick else TURN_PAIRS
        translations = Translations(args.robot, turn_pairs=pairs) if free_body else None
        report = {"robot": args.robot, "rows": rows, "epochs": epochs,
                  "held_out": {k: len(v) for k, v in data.items()},
                  "fast": evaluate(fast.predict, data, translations),
                  "variants": {}}  # fmt: skip
        if translations is not None:
            shipped = load_pretrained(args.robot, "embed")
            report["shipped"] = evaluate(shipped.predict, data, translations, baseline)
        for v in variants:
            start = time.perf_counter()
            groups = 20 if args.quick else 2000
            report["variants"][v] = train_variant(
                v, args.robot, rows, epochs, data, groups, translations, baseline
            )
            print(f"{v}: {report['variants'][v]} ({time.perf_counter() - start:.0f} s)",
                  file=sys.stderr, flush=True)  # fmt: skip
    _print(report)
    print_json(args, report)


def _print(report: dict) -> None:
    names = list(report["held_out"])
    label = {"uniform": "MRE uniform", "short": "MRE short",
             "recall-uniform": "recall@10 uniform", "recall-short": "recall@10 short",
             "recall-uniform-large": "recall@10 uniform (large)",
             "recall-short-large": "recall@10 short (large)"}  # fmt: skip
    fmt = lambda n, v: f"{100 * v:.2f} %" if not n.startswith("recall") else f"{v:.3f}"  # noqa: E731
    print(f"\n{report['robot']}: {report['rows']} distilled motions, {report['epochs']} epochs")
    fast = report["fast"]
    bias = [f"{n} bias {end}" for n in names if f"{n} bias low" in fast
            for end in ("low", "high")]  # fmt: skip
    probe = [k for k in fast if k.startswith(("translation", "turn")) and k.endswith("R2")]
    ends = {"low": "smallest", "high": "largest"}
    heads = [label[n] for n in names]
    heads += [f"{b.split()[0]} error, {ends[b.split()[-1]]} tenth" for b in bias]
    heads += [f"R² {k.split()[0]}s {k.split()[1]} m" for k in probe]
    print(markdown_head("variant", *heads, "φ multiply-adds", "train s"))
    signed = lambda v: f"{100 * v:+.1f} %"  # noqa: E731

    def cells(r):
        out = [fmt(n, r[n]) for n in names] + [signed(r[b]) for b in bias]
        return " | ".join(out + [f"{r[k]:.2f}" for k in probe])

    print(f"| `fast` (pairwise) | {cells(fast)} | | |")
    if "shipped" in report:
        print(f"| shipped (`models/{report['robot']}/embed`) | {cells(report['shipped'])} | | |")
    for v, r in report["variants"].items():
        macs = f"{r['phi_macs']:,}".replace(",", " ")
        print(f"| {v} | {cells(r)} | {macs} | {r['seconds']:.0f} |")
    rows = [("shipped", report["shipped"])] if "shipped" in report else []
    rows += list(report["variants"].items())
    paired = [k for k in (rows[0][1] if rows else {}) if k.endswith(" vs fast")]
    if paired:
        print("\nrecall@10 minus `fast`'s, 95 % interval: " + ", ".join(paired))
        for v, r in rows:
            cells = [f"{d:+.3f} [{lo:+.3f}, {hi:+.3f}]" for d, lo, hi in (r[k] for k in paired)]
            print(f"| {v} | " + " | ".join(cells) + " |")
    shifts = [k for k in probe if k.startswith("translation")]
    if shifts:
        spread = " / ".join(f"{fast[k.replace('R2', 'spread')]:.3f}" for k in shifts)
        lengths = " / ".join(k.split()[1] for k in shifts)
        print(f"\n(translations: the labels' spread of log SV over orientations, {lengths} m: "
              f"{spread})")  # fmt: skip


if __name__ == "__main__":
    main()
