"""`EmbedModel`: a trained swept-volume embedding served in numpy and C.

:class:`EmbedModel` evaluates φ of the :class:`~sv_planning.learn.embed_net.EmbedNet` it was
loaded with (its weights packed once, :func:`~sv_planning.learn.packing.pack_embed_net`),
SV′ between states from their served rows (:meth:`EmbedModel.sv_rows`), and a planner's
whole query against a cache of rows in one C call (:meth:`EmbedModel.query_cache`, what
:class:`~sv_planning.planning.EmbeddingDistance` uses).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import SVPlanningError
from . import packing
from .checkpoint_io import META, CheckpointError
from .embed_net import EmbedArchitecture, EmbedNet
from .served import ServedModel, as_batch

#: The format of an embedding's checkpoint (its JSON's ``format``).
FORMAT = "sv-planning-embed/1"
#: The recipe and ``kind`` an embedding's checkpoint records.
KIND = "embed"

#: ``embed_query``'s coupling rows for a model without coupling terms.
_NO_BLOCKS = (np.zeros(0, dtype=np.float32),) * 2


class EmbedModel(ServedModel):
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
        packed: the served weights (:class:`~sv_planning.learn.packing.PackedEmbed`).
    """

    FORMAT = FORMAT
    SECTIONS = ("robot", "architecture", "scale", "label")
    kind = KIND

    def __init__(self, net: EmbedNet, meta: dict, path: Path | None = None):
        super().__init__(net, meta, path)
        arch = net.arch
        self.dim = arch.metric_dim
        self.quad = arch.quad
        self.coupling = arch.coupling
        self.frame = arch.frame
        self.scale = net.scale
        p = self.packed = packing.pack_embed_net(net)
        self._layers = p.mlp.layers
        self._c_weights = (p.mlp.dims, p.mlp.first_w, p.mlp.half_w, p.mlp.flat_b)
        self._inputs, self._outputs = int(p.mlp.dims[0]), int(p.mlp.dims[-1])
        self._trig = p.trig
        self._all_trig = list(arch.trig) == list(range(arch.dof))
        self._s = np.float32(self.scale)
        self._omega, self._inv, self._wave0 = p.omega, p.invariant, p.wave0
        # the coupling terms' layout (empty without them)
        inv = tuple(arch.invariant) if arch.frame else ()
        self.coupled = Coupled(arch.coupling, arch.frame, arch.dof, inv, p.pad)
        self._kernel = p.kernel

    def __repr__(self) -> str:
        arch = self.net.arch
        hidden = "x".join(map(str, arch.hidden))
        quad = f", quad={self.quad}" if self.quad else ""
        waves = f", fourier={arch.fourier}" if arch.fourier else ""
        waves += f", coupling={arch.coupling}" if arch.coupling else ""
        waves += f", frame={arch.frame}" if arch.frame else ""
        name = f"{self.robot_name!r}, dof={self.dof}"
        return f"EmbedModel({name}, hidden={hidden}, dim={arch.dim}{quad}{waves})"

    @classmethod
    def network(cls, path: Path, meta: dict) -> EmbedNet:
        """The untrained :class:`EmbedNet` a checkpoint's JSON describes (its weights unread).

        Raises:
            CheckpointError: no valid architecture, bounds or scale, or a network of another
                dof than the robot's.
        """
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
        return net

    def serving_digest(self) -> str:
        """sha256 of the served weights: what φ depends on (an index's check of its model)."""
        import hashlib

        h = hashlib.sha256()
        p = self.packed
        for arr in (p.mlp.dims, p.mlp.first_w, p.mlp.half_w, p.mlp.flat_b, p.skip):
            h.update(np.ascontiguousarray(arr).tobytes())
        return h.hexdigest()

    # -- φ
    def phi(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(E, a) in m³ units, float32, for configurations (n, M) already checked.

        :meth:`embed` without its checks (shape and finiteness), for callers that checked
        their states once (a planner's metric, an index); E is a view into a larger array.
        """
        Qf = np.asarray(Q, dtype=np.float32)
        n, m, k = len(Qf), Qf.shape[1], len(self._trig)
        if k:
            x = np.empty((n, self._inputs), dtype=np.float32)
            x[:, :m] = Qf
            t = Qf if self._all_trig else Qf[:, self._trig]
            np.sin(t, out=x[:, m : m + k])
            np.cos(t, out=x[:, m + k :])
        else:
            x = np.ascontiguousarray(Qf)
        out = np.empty((n, self._outputs), dtype=np.float32)
        if n <= packing.STATES_IN_C_LOOP:  # per-call overhead dominates: the C loop
            packing.native.forward_all(*self._c_weights, x, out)
        else:
            rows = packing.STATE_ROWS_PER_PASS
            for lo in range(0, n, rows):
                h = x[lo : lo + rows]
                for i, (w, b) in enumerate(self._layers):
                    h = h @ w
                    h += b
                    if i + 1 < len(self._layers):
                        np.maximum(h, 0.0, out=h)
                out[lo : lo + rows] = h
        E = out[:, :-1]
        E[:, : self.dim + self.quad] += Qf @ self.packed.skip
        if self.coupled:  # G′ and H′ in the precision the C loop keeps them in
            w = self.dim + self.quad
            gh = E[:, w : w + self.coupled.matrices]
            gh[:] = gh.astype(packing.WEIGHT_DTYPE)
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

    def query_cache(self, q, new, F, A, start: int, origin, out, nearest: bool = False,
                    blocks=None):  # fmt: skip
        """φ of the query state ``q`` (M,) and of ``new`` nodes (m, M), float64, one query: in C.

        The nodes are appended to a cache at rows ``start..``: ``F`` (cap / 8, stride, 8)
        float32 holds ``[E - origin, ‖E - origin‖², 1]`` (with a quadratic part, that for e
        and then for u), eight rows to a block, number by number
        (:class:`~sv_planning.planning.embedding.EmbeddingCache`), ``A`` (cap,) the
        a terms, ``origin`` (d + r,) is set from the first node when ``start`` is 0;
        ``blocks`` the coupling terms' rows, eight to a block: the states (cap / 8, M, 8)
        float32 and G′, H′ (cap / 8, :attr:`Coupled.matrices`, 8) in :attr:`Coupled.dtype`
        (None without them); ``out`` (start + m,) float64 receives SV′ from the query to
        every cached row (see ``_mlp.c``'s ``embed_query``). Returns None, or with
        ``nearest`` the index of the least of them (the first of equals; ``out`` is then
        empty: no distances are stored).

        Raises:
            ValueError: buffers that do not fit the model's sizes (checked in C).
        """
        states, matrices = _NO_BLOCKS if blocks is None else blocks
        return packing.native.embed_query(
            self._kernel, q, new, F, A, start, origin, out, nearest, states, matrices
        )

    def embed(self, Q) -> tuple[np.ndarray, np.ndarray]:
        """φ of configurations (n, M) or (M,): ``E`` (n, d + r + W) float32, ``a`` (n,) float32.

        Without coupling terms (W = 0), SV′(q1, q2) = a1 + a2 + ‖ΔE[:d]‖ + ‖ΔE[d:]‖² in m³,
        ΔE = E1 − E2 (:func:`sv_of`); with them, :meth:`sv_rows` gives SV′ from the rows and
        their configurations.

        Raises:
            SVPlanningError: wrong shapes or non-finite values.
        """
        E, a = self.phi(as_batch(Q, self.dof, "Q"))
        return np.ascontiguousarray(E), np.ascontiguousarray(a)

    def predict(self, q1, q2) -> np.ndarray:
        """SV′ in m³ for configurations (n, M) or (M,), float64 (n,); one side may be one row."""
        a = as_batch(q1, self.dof, "q1")
        b = as_batch(q2, self.dof, "q2")
        if a.shape != b.shape and len(a) != 1 and len(b) != 1:
            raise SVPlanningError(f"q1 has {len(a)} rows and q2 {len(b)}; expected equal or 1")
        E1, a1 = self.phi(a)
        E2, a2 = self.phi(b)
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


@dataclass(frozen=True)
class Coupled:
    """Where G(q) and H(q) sit in a served row, and how a cache keeps them.

    A served row of :meth:`EmbedModel.embed` ends in ``rows × dof`` numbers of G′ (row by
    row), ``frame × P`` of H′ (P the ``frame_coordinates``) and ``pad`` zeros (which make
    the network's outputs whole vectors for the C loop). G′ and H′ are rounded to the
    precision of the network's later weights (:attr:`dtype`: float16 where the C loop reads
    float16), so a cache can hold them in that type: per state its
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
    def dtype(self) -> type:
        """The type G′ and H′ are rounded to and a cache keeps them in: the later weights'."""
        return packing.WEIGHT_DTYPE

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

