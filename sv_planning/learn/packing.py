"""Trained networks packed for the C serving loops (``_mlp.c``) and for numpy's BLAS.

Both served models, the pairwise :class:`~sv_planning.learn.model.NumpyMLP` and the
embedding's :class:`~sv_planning.learn.embed_model.EmbedModel`, fold their input
normalisation into the first layer and then pack the same way (:func:`pack_layers`): the
first layer's weights stay float32, every later layer's are rounded to float16 once, and
every batch size uses the rounded values (the C loop reads them as float16 where the CPU
converts in hardware, BLAS reads the same values as float32). Half the bytes let a
paper-size network's weights stay in a core's L2 cache. The embedding's query (one C call
per planner query) takes its model as one :data:`native` ``PackedEmbedding``, built and
checked once here (:func:`pack_embedding`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from torch import nn

from .._native import kernel

#: The small-batch loops (_mlp.c), in the best build for this CPU.
native = kernel("sv_planning.learn._mlp")

#: The type the C loops read the later layers' weights in: float16 where the CPU converts
#: it in hardware, else the same float16-rounded values as float32 (bit-identical results).
WEIGHT_DTYPE = np.float16 if native.weight_bytes == 2 else np.float32

#: Up to this many pairs go through the pairwise network's C loop (``predict``) instead of
#: numpy's BLAS; at most PAIRS_IN_C_LOOP_LARGE for networks of more than LARGE_NETWORK
#: parameters. The crossovers, measured on a 2-core Xeon with new pairs on every call (as a
#: planner asks): about 80 pairs for 128-128 (96 with one BLAS thread), about 20 for
#: 1024-512-256 (about 56 with one BLAS thread, as in a planner's solve).
PAIRS_IN_C_LOOP = 64
PAIRS_IN_C_LOOP_LARGE = 24
LARGE_NETWORK = 200_000

#: Up to this many states go through the embedding's C loop (``forward_all``), more through
#: BLAS: φ of one state is a far smaller pass than a symmetric pair's two, so its crossover
#: comes earlier.
STATES_IN_C_LOOP = 16

#: Rows per BLAS pass of the pairwise network, through buffers allocated once per call: a
#: pass over thousands of rows at once allocates megabytes of temporaries per layer, and
#: their page faults cost more than the products (docs/learning.md, "Speed").
PAIR_ROWS_PER_PASS = 1024
#: Rows per BLAS pass of the embedding network (its layers allocate per pass; its last
#: layer is wide, so fewer passes pay).
STATE_ROWS_PER_PASS = 2048


@dataclass(frozen=True, eq=False)
class PackedLayers:
    """A ReLU MLP's weights as the C loops and BLAS read them.

    Attributes:
        layers: ``(W (in, out), b (out,))`` per layer, float32, the later layers' weights
            float16-rounded (what BLAS multiplies by).
        dims: the layer sizes, int32 (L + 1,).
        first_w: the first layer's weights, float32, row-major.
        half_w: the later layers' weights one after the other, in :data:`WEIGHT_DTYPE`.
        flat_b: every layer's biases one after the other, float32.
    """

    layers: list[tuple[np.ndarray, np.ndarray]]
    dims: np.ndarray
    first_w: np.ndarray
    half_w: np.ndarray
    flat_b: np.ndarray

    @property
    def parameters(self) -> int:
        """Multiply-adds of one row through the layers (the weights' count)."""
        return int(self.dims[:-1] @ self.dims[1:])


def pack_layers(first: tuple[np.ndarray, np.ndarray], later) -> PackedLayers:
    """Pack ``first`` ``(W, b)`` (float64, kept float32) and the ``later`` layers (rounded)."""
    half = [np.ascontiguousarray(w, dtype=np.float16) for w, _ in later]
    layers = [(np.ascontiguousarray(first[0], dtype=np.float32),
               np.asarray(first[1], dtype=np.float32))]  # fmt: skip
    layers += [
        (np.ascontiguousarray(h, dtype=np.float32), np.asarray(b, dtype=np.float32))
        for h, (_, b) in zip(half, later)
    ]
    return PackedLayers(
        layers=layers,
        dims=np.array([layers[0][0].shape[0]] + [w.shape[1] for w, _ in layers], np.int32),
        first_w=layers[0][0].ravel(),
        half_w=np.concatenate([h.ravel() for h in half]).astype(WEIGHT_DTYPE),
        flat_b=np.concatenate([b for _, b in layers]).astype(np.float32),
    )


def _wb(m: nn.Linear) -> tuple[np.ndarray, np.ndarray]:
    """A linear layer's (W (in, out), b) in float64."""
    return m.weight.detach().cpu().double().numpy().T, m.bias.detach().cpu().double().numpy()


def pack_svnet(net) -> PackedLayers:
    """A pairwise :class:`~sv_planning.learn.model.SVNet`'s layers on the raw rows.

    The input normalisation and the feature map are folded into the first layer, so a row
    of input is ``[q1, q2]`` (pair features) or ``[q1, q2, |q2 − q1|, trig or path
    features]`` (midpoint features).
    """
    arch = net.arch
    weights = [_wb(m) for m in net.mlp if isinstance(m, nn.Linear)]
    c = net.centre.cpu().double().numpy()
    r = net.half_range.cpu().double().numpy()
    w1, b1 = weights[0]
    M = arch.dof
    if arch.features == "pair":
        wa, wb = w1[:M], w1[M:]
        first = np.vstack([wa / r[:, None], wb / r[:, None]])
        bias = b1 - (c / r) @ (wa + wb)
    else:  # m = (a + b)/2 (kept coordinates), d = b - a, |d| = |q2 - q1| / r, then trig
        k = len(arch.kept)
        wm = np.zeros((M, w1.shape[1]))
        wm[arch.kept] = w1[:k]
        wd, wabs = w1[k : k + M], w1[k + M : k + 2 * M]
        first = np.vstack(
            [
                (wm / 2 - wd) / r[:, None],
                (wm / 2 + wd) / r[:, None],
                wabs / r[:, None],
                w1[k + 2 * M :],
            ]
        )
        bias = b1 - (c / r) @ wm
    return pack_layers((first, bias), weights[1:])


@dataclass(frozen=True, eq=False)
class PackedEmbed:
    """An :class:`~sv_planning.learn.embed_net.EmbedNet` as its served model evaluates it.

    The network's outputs are reordered to ``E = [s e, s waves' amplitudes, √s u, G′, H′,
    pad zeros]`` and then a before its softplus, the input normalisation and the scales
    folded in (G′ = s G / half-range per column, H′ = s H / √2), so a served row needs no
    arithmetic beyond the layers, the skip ``q @ skip`` added to e and u, and the waves'
    turn.

    Attributes:
        mlp: the layers (:class:`PackedLayers`), on the raw row ``[q, sin q_trig, cos q_trig]``.
        skip: the skip's linear part on raw q, float32 (M, d + 2K + r).
        trig: the revolute coordinates that feed sin and cos, intp.
        omega: the waves' frequencies, float32 (K, P) ((0, 0) without waves).
        invariant: the waves' phase coordinates p, intp (empty without waves).
        wave0: the first column of the waves in E (d).
        pad: zero outputs after G′ and H′ that make the last layer a multiple of 16 wide.
        kernel: the whole model as ``_mlp.embed_query`` takes it (``PackedEmbedding``),
            every size in it checked once, at construction.
    """

    mlp: PackedLayers
    skip: np.ndarray
    trig: np.ndarray
    omega: np.ndarray
    invariant: np.ndarray
    wave0: int
    pad: int
    kernel: object


def pack_embed_net(net) -> PackedEmbed:
    """Fold and pack an :class:`~sv_planning.learn.embed_net.EmbedNet` (:class:`PackedEmbed`)."""
    arch = net.arch
    c = net.centre.double().numpy()
    r = net.half_range.double().numpy()
    lin = [m for m in net.body if isinstance(m, nn.Linear)]
    # first layer on the raw row [q, sin q_trig, cos q_trig]: fold (q - c) / r in
    w1, b1 = _wb(lin[0])
    k = len(arch.kept)
    first = np.zeros((arch.dof + 2 * len(arch.trig), w1.shape[1]))
    first[arch.kept] = w1[:k] / r[arch.kept, None]
    first[arch.dof :] = w1[k:]
    bias = b1 - (c[arch.kept] / r[arch.kept]) @ w1[:k]
    s = net.scale
    d, rq, k = arch.dim, arch.quad, 2 * arch.fourier
    # the head's outputs reordered to [e, amplitudes, u, a]: E is then every output but
    # the last, once the amplitudes are turned into waves
    order = list(range(d)) + list(range(d + 1 + rq, d + 1 + rq + k))
    order += list(range(d + 1, d + 1 + rq)) + [d]
    head_w, head_b = _wb(net.head)
    head_w, head_b = head_w[:, order], head_b[order]
    # G and H join the head's outputs before a: [s G / r (per column), s H / √2] so that
    # (G1 − G2) Δq and H Δp on raw coordinates give the served terms (EmbedModel.sv_rows)
    c_rows, f_rows, m = arch.coupling, arch.frame, arch.dof
    if c_rows:
        g_fold = np.tile(s / r, c_rows)
        gw, gb = _wb(net.ghead)
        head_w = np.concatenate([head_w[:, :-1], gw * g_fold, head_w[:, -1:]], 1)
        head_b = np.concatenate([head_b[:-1], gb * g_fold, head_b[-1:]])
    if f_rows:
        f_fold = s / math.sqrt(2.0)
        fw, fb = _wb(net.fhead)
        head_w = np.concatenate([head_w[:, :-1], fw * f_fold, head_w[:, -1:]], 1)
        head_b = np.concatenate([head_b[:-1], fb * f_fold, head_b[-1:]])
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
    # MLP (to e and u only: G, H and the pad have none, so the served skip leaves them out)
    fold = np.concatenate([np.full(d + k, s), np.full(rq, math.sqrt(s))])
    fold = np.concatenate([fold, np.ones(arch.coupled_width + pad)])  # G, H: folded above
    served = np.ascontiguousarray((fold * skip / r[:, None])[:, : d + k + rq], dtype=np.float32)
    head_b = head_b.copy()
    head_b[:-1] -= (c / r) @ skip
    head_w = head_w.copy()  # the scales folded into the E columns (a: softplus first)
    head_w[:, :-1] *= fold
    head_b[:-1] *= fold
    mlp = pack_layers((first, bias), [_wb(m) for m in lin[1:]] + [(head_w, head_b)])
    # the waves: E[:, d + 2j : d + 2j + 2] turned by ω_j · q[invariant]
    omega = net.omega.detach().numpy() if k else np.zeros((0, 0))
    omega = np.ascontiguousarray(omega, dtype=np.float32)
    invariant = np.asarray(arch.invariant if k else (), dtype=np.intp)
    frame_coordinates = arch.invariant if f_rows else ()
    packed = pack_embedding(
        mlp, np.asarray(arch.trig, np.int32), served, float(s), arch.metric_dim, omega,
        invariant.astype(np.int32), d, c_rows, f_rows, np.asarray(frame_coordinates, np.int32),
        pad,
    )  # fmt: skip
    return PackedEmbed(mlp, served, np.asarray(arch.trig, dtype=np.intp), omega, invariant, d,
                       pad, packed)  # fmt: skip


def pack_embedding(mlp: PackedLayers, trig, skip, scale: float, metric_dim: int, omega,
                   invariant, wave0: int, coupling: int, frame: int, frame_coordinates,
                   pad: int):  # fmt: skip
    """The ``_mlp.PackedEmbedding`` of an embedding's packed layers and its served layout.

    The one place that writes the model's part of ``embed_query`` out, in its order.

    Raises:
        ValueError: buffers whose sizes do not fit together (checked in C, once).
    """
    return native.PackedEmbedding(
        mlp.dims, mlp.first_w, mlp.half_w, mlp.flat_b, trig, skip, scale, metric_dim, omega,
        invariant, wave0, coupling, frame, frame_coordinates, pad,
    )  # fmt: skip
