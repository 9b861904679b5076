"""`EmbeddingDistance`: SV′ from a learned embedding, with φ cached per planner node.

The embedding network (:class:`~sv_planning.learn.embed_model.EmbedModel`) predicts, from
served rows E = [e, u, G′, H′] and the per-state term a,

    SV′(q1, q2) = a1 + a2 + √(‖e1 − e2‖² + ‖(G′1 − G′2) Δq‖² + ‖H′1 Δp‖² + ‖H′2 Δp‖²)
                  + ‖u1 − u2‖²      (m³),

with e holding the learned vector and, for a free-flying body, its waves (turned by the
angles of its position), u empty for a model without the quadratic term, Δq = q1 − q2, Δp
its shift-invariant coordinates (a free body's position), and G′, H′ the coupling matrices
(C × M and F × P; none where C = F = 0: the root is then ‖e1 − e2‖). Every part is per
state, so φ(q) = (E(q), a(q)) can be computed once per state. A planner's
nearest-neighbour query goes through :meth:`Metric.node_distances` with the planner's
:class:`~sv_planning.planning.graph.NodeArray`; this metric keeps φ of every node of that
array in an :class:`EmbeddingCache` (keyed by the array, dropped with it) and evaluates φ
only for the query state and the nodes added since the last query, in one call. The pass
over the cache is one matrix product:

    ‖e_i − e‖² = ‖e_i − o‖² + ‖e − o‖² − 2 (e_i − o)·(e − o),

the same for u, with ‖e_i − o‖² stored per node and the origin ``o`` the first cached
node's vector, which keeps the float32 cancellation small for near neighbours; the coupling
terms are added to the root's square from each row's stored state and G′, H′.
``distances(q, Q)`` for any ``Q`` (no cache) computes φ of ``Q`` and uses the same
arithmetic, so both give the same numbers.
"""

from __future__ import annotations

import time
import weakref

import numpy as np

from ..errors import MetricError
from ..robots import Robot
from .metric import Metric

#: A query whose state and new nodes number at most this goes through one C call
#: (:meth:`EmbeddingCache.append_and_query`); more new nodes (a roadmap handed over at
#: once) go through numpy's BLAS.
C_ROWS = 16

#: ``EmbeddingIndex.nearest(method="auto")`` passes over every state below this many
#: stored states and asks the kd-tree from there on: with the shipped embeddings the two
#: cost the same at about 10⁵ states (python -m benchmarks.embedding.roadmap; docs/learning.md).
BRUTE_BELOW = 100_000
#: Candidates beyond k that the brute-force pass re-scores in float64.
BRUTE_MARGIN = 16


def _eights(rows: int) -> int:
    """``rows`` (at least one) rounded up to a multiple of eight: whole blocks of rows."""
    return 8 * -(-max(1, rows) // 8)


#: ``append_and_query``'s array of distances where it hands back only the nearest
_NO_DISTANCES = np.empty(0)


def _dead():  # a weak reference that was never alive
    return None


class EmbeddingCache:
    """φ of the first ``n`` rows of one NodeArray: vectors, their squared norms, a terms.

    Args:
        dim: d, the length of e.
        capacity: rows to allocate at first (rounded up to a multiple of eight).
        quad: r, the length of u (0: none).
        coupled: the model's coupling terms (:class:`~sv_planning.learn.embed_model.Coupled`;
            None or empty: none).

    Every per-row number is kept eight rows to a block, number by number, which the C
    pass reads as vectors of eight rows: the rows ``[e − o, ‖e − o‖², 1]`` (then
    ``[u − o, ‖u − o‖², 1]`` with a quadratic part) in (capacity / 8, width, 8) float32,
    and with coupling terms each row's state and its G′ and H′ (:attr:`blocks`:
    (capacity / 8, M, 8) float32 and (capacity / 8, G′ and H′, 8) in the model's weight
    type).

    Attributes:
        n: rows cached.
        generation: the NodeArray generation they belong to (its ``clear()`` bumps it).
    """

    def __init__(self, dim: int, capacity: int = 1024, quad: int = 0, coupled=None):
        # rows [e - o, ‖e - o‖², 1] (then [u - o, ‖u - o‖², 1] with a quadratic part): the
        # product with [-2 (e_q - o), 1, ‖e_q - o‖²] gives ‖e - o‖² - 2 (e - o)·(e_q - o) +
        # ‖e_q - o‖² = ‖e - e_q‖², the one with its u column that for u
        self.width = dim + 2 + (quad + 2 if quad else 0)
        cap = _eights(capacity)
        self._F = np.empty((cap // 8, self.width, 8), dtype=np.float32)
        self._a = np.empty(cap, dtype=np.float32)
        self._V = np.zeros((self.width, 2 if quad else 1), dtype=np.float32)
        self._V[dim, 0] = 1.0
        if quad:
            self._V[-2, 1] = 1.0
        self.dim = dim
        self.quad = quad
        self._u = slice(dim + 2, dim + 2 + quad)  # u's columns in a row
        self.origin: np.ndarray | None = None
        self.n = 0
        self.generation: int | None = None
        self.coupled = coupled if coupled else None
        self.blocks: tuple[np.ndarray, np.ndarray] | None = None
        if self.coupled:
            self._gh_dtype = self.coupled.dtype
            self.blocks = self._blank(self.capacity)

    def __len__(self) -> int:
        return self.n

    @property
    def capacity(self) -> int:
        """Rows the storage holds (a multiple of eight)."""
        return len(self._a)

    def reset(self, generation: int | None) -> None:
        """Forget every row (the storage is kept)."""
        self.n = 0
        self.origin = None
        self.generation = generation

    def _reserve(self, need: int) -> None:
        if need > self.capacity:
            cap = _eights(max(need, 2 * self.capacity))
            F = np.empty((cap // 8,) + self._F.shape[1:], dtype=np.float32)
            F[: len(self._F)] = self._F
            a = np.empty(cap, dtype=np.float32)
            a[: self.n] = self._a[: self.n]
            self._F, self._a = F, a
            if self.blocks is not None:
                new = self._blank(cap)
                for old, grown in zip(self.blocks, new):
                    grown[: len(old)] = old
                self.blocks = new

    def _blank(self, cap: int) -> tuple[np.ndarray, np.ndarray]:
        count, cp = cap // 8, self.coupled
        return (np.zeros((count, cp.dof, 8), np.float32),
                np.zeros((count, cp.matrices, 8), self._gh_dtype))  # fmt: skip

    def rows(self, index=None) -> np.ndarray:
        """The cached rows (all, or ``index``) one by one, (n, width) float32 (a copy)."""
        if index is None:
            blocks = -(-self.n // 8)
            return self._F[:blocks].transpose(0, 2, 1).reshape(-1, self.width)[: self.n]
        return self._F[index // 8, :, index % 8]

    def append(self, E: np.ndarray, a: np.ndarray, Q: np.ndarray | None = None) -> None:
        """Add rows (m, d + r + W) and (m,); ``Q`` (m, M), their states, with coupling terms."""
        m = len(E)
        if not m:
            return
        w = self.dim + self.quad
        if self.origin is None:
            self.origin = E[0, :w].copy()
        need = self.n + m
        self._reserve(need)
        rows = np.empty((m, self.width), dtype=np.float32)
        d = self.dim
        np.subtract(E[:, :d], self.origin[:d], out=rows[:, :d])
        rows[:, d] = np.einsum("ij,ij->i", rows[:, :d], rows[:, :d])
        rows[:, d + 1] = 1.0
        if self.quad:
            u = rows[:, self._u]
            np.subtract(E[:, d:w], self.origin[d:], out=u)
            rows[:, -2] = np.einsum("ij,ij->i", u, u)
            rows[:, -1] = 1.0
        at = np.arange(self.n, need)
        self._F[at // 8, :, at % 8] = rows
        if self.coupled:
            if Q is None:
                raise MetricError("a cache with coupling terms needs the rows' states")
            X, GH = self.blocks
            X[at // 8, :, at % 8] = Q
            GH[at // 8, :, at % 8] = E[:, w : w + self.coupled.matrices]
        self._a[self.n : need] = a
        self.n = need

    def _coupled_terms(self, E: np.ndarray, q: np.ndarray, index=None) -> np.ndarray:
        """The coupling terms from the query (its row ``E``, state ``q``) to the cached rows."""
        if index is None:
            index = np.arange(self.n)
        cp = self.coupled
        X, GH = (b[index // 8, :, index % 8] for b in self.blocks)
        Gq, Hq = cp.split(np.asarray(E[self.dim + self.quad :], np.float32)[None])
        return cp.terms(Gq, Hq, *cp.split(GH.astype(np.float32)), np.asarray(q, np.float32) - X)

    @property
    def vectors(self) -> np.ndarray:
        """E − origin of the cached rows (n, d + r), float32 (a copy)."""
        F = self.rows()
        if not self.quad:
            return F[:, : self.dim]
        return np.concatenate([F[:, : self.dim], F[:, self._u]], 1)

    @property
    def a(self) -> np.ndarray:
        """The per-state terms of the cached rows (n,), float32 (a view)."""
        return self._a[: self.n]

    def append_and_query(self, model, q: np.ndarray, new: np.ndarray, nearest: bool = False):
        """φ of the query state ``q`` (M,) and of ``new`` nodes (m, M), those appended, one query.

        The same arithmetic as :meth:`append` and :meth:`query`, in one C call of ``model``
        (an EmbedModel): what keeps a planner's query near a Euclidean one's cost. ``q`` and
        ``new`` are float64 and C-contiguous (``new`` may be a view of a NodeArray's rows).
        Returns SV′ to every cached row, or with ``nearest`` the index of the least (the
        first of equals; the pass then stores no distances).
        """
        m = len(new)
        if self.n + m > self.capacity:
            self._reserve(self.n + m)
        if self.origin is None:  # set from the first node
            self.origin = np.zeros(self.dim + self.quad, dtype=np.float32)
        out = _NO_DISTANCES if nearest else np.empty(self.n + m)
        best = model.query_cache(q, new, self._F, self._a, self.n, self.origin, out, nearest,
                                 self.blocks)  # fmt: skip
        self.n += m
        return best if nearest else out

    def query(self, e: np.ndarray, a: float, index=None, q=None) -> np.ndarray:
        """SV′ from a state with embedding ``(e, a)`` to the cached rows (all, or ``index``).

        ``q``: the state itself, which the coupling terms need.
        """
        F, A = self.rows(index), self._a[: self.n]
        if index is not None:
            A = A[index]
        V, d = self._V, self.dim
        c = np.subtract(e[:d], self.origin[:d], out=V[:d, 0])
        V[d + 1, 0] = c @ c
        c *= -2.0
        if self.quad:
            cu = np.subtract(e[d : d + self.quad], self.origin[d:], out=V[self._u, 1])
            V[-1, 1] = cu @ cu
            cu *= -2.0
        d2 = F @ V
        if self.coupled:
            if q is None:
                raise MetricError("a cache with coupling terms needs the query's state")
            d2[:, 0] += self._coupled_terms(e, q, index)
        np.maximum(d2, 0.0, out=d2)
        out = np.sqrt(d2[:, 0])
        if self.quad:
            out += d2[:, 1]
        out += A
        out = out.astype(np.float64)
        out += float(a)
        return out


class EmbeddingDistance(Metric):
    """SV′ from a learned embedding: per-state φ cached for the nodes a planner stores.

    Args:
        model: an :class:`~sv_planning.learn.embed_model.EmbedModel`
            (``load_pretrained(robot, "embed")`` or ``EmbedModel.load``).
        robot: if given, the model must have been trained for this robot.

    Raises:
        MetricError: ``model`` is not an EmbedModel.
        CheckpointError: the model was made for another robot.
    """

    name = "embedding"

    def __init__(self, model, robot: Robot | None = None):
        from ..learn.embed_model import EmbedModel

        if not isinstance(model, EmbedModel):
            raise MetricError(f"EmbeddingDistance needs an EmbedModel, got {type(model).__name__}")
        super().__init__(model.dof)
        if robot is not None:
            model.check_robot(robot)
        self.model = model
        self._caches: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
        self._last = (_dead, _dead)  # weak references to the last array asked and its cache
        self.phi_rows = 0  # states φ was evaluated for (queries and nodes), for reports

    def __repr__(self) -> str:
        return f"EmbeddingDistance({self.model!r})"

    def cache(self, nodes) -> EmbeddingCache:
        """The cache of ``nodes`` (created empty on first use; stale ones are reset)."""
        last, cache = self._last
        if last() is not nodes or (cache := cache()) is None:  # a tree planner asks one array
            cache = self._caches.get(nodes)
            if cache is None:
                cache = EmbeddingCache(
                    self.model.dim, nodes.capacity, self.model.quad, self.model.coupled
                )
                cache.generation = nodes.generation
                self._caches[nodes] = cache
            self._last = (weakref.ref(nodes), weakref.ref(cache))
        if cache.generation != nodes.generation or cache.n > nodes.n:
            cache.reset(nodes.generation)
        return cache

    def _phi(self, Q: np.ndarray):
        self.phi_rows += len(Q)
        return self.model.phi(Q)

    def node_distances(self, q, nodes, index=None) -> np.ndarray:
        """Distances from ``q`` to ``nodes`` (all, or rows ``index``), with φ cached per node.

        One φ evaluation covers the query state and every node added since the last call.
        """
        a = self._config(q, "q")
        if nodes.n == 0:
            return np.empty(0)
        if index is None:
            out = self._one_call(a, nodes, nearest=False)
            if out is not None:
                return out
        start = time.perf_counter()
        cache = self.cache(nodes)
        new = nodes.states[cache.n : nodes.n]
        rows = np.concatenate([a[None], new]) if len(new) else a[None]
        E, A = self._phi(rows)
        cache.append(E[1:], A[1:], rows[1:])
        if index is not None:
            index = np.asarray(index, dtype=np.intp)
        out = cache.query(E[0], A[0], index, a)
        self.seconds += time.perf_counter() - start
        self.calls += 1
        return out

    def nearest_node(self, q, nodes) -> int:
        """The index of the node nearest to ``q`` under SV′, φ cached as in :meth:`node_distances`.

        With at most ``C_ROWS`` new nodes it is one C call that also takes the ``argmin``, so
        a tree planner's step builds no array of distances.
        """
        a = self._config(q, "q")
        if nodes.n == 0:
            raise MetricError("nearest_node needs at least one node")
        best = self._one_call(a, nodes, nearest=True)
        return super().nearest_node(a, nodes) if best is None else best

    def _one_call(self, a: np.ndarray, nodes, nearest: bool):
        """The query of ``a`` against every node in one C call, the new nodes' φ appended.

        None where that path does not apply: ``C_ROWS`` or more new nodes, or a query that
        is not C-contiguous.
        """
        start = time.perf_counter()
        cache = self.cache(nodes)
        if nodes.n - cache.n >= C_ROWS or not a.flags.c_contiguous:
            return None
        new = nodes.states[cache.n :]  # the rows added since
        self.phi_rows += 1 + len(new)
        out = cache.append_and_query(self.model, a, new, nearest)
        self.seconds += time.perf_counter() - start
        self.calls += 1
        return out

    def _distances(self, q, Q):
        E, A = self._phi(np.concatenate([q[None], Q]))
        cache = EmbeddingCache(self.model.dim, len(Q), self.model.quad, self.model.coupled)
        cache.append(E[1:], A[1:], Q)
        return cache.query(E[0], A[0], q=q)

    def _pairwise(self, A, B):
        return self.model.predict(A, B)


class EmbeddingIndex:
    """The k nearest stored states under the embedding's SV′, through a kd-tree over E.

    For a roadmap built once and queried many times (10⁵–10⁶ states): φ of every state is
    computed once, in batches through BLAS, and scipy's ``cKDTree`` is built over the
    vectors [e, λ u, α], α = a − min a the state's a above the smallest (u left out for
    λ = 0 or a model without u), a query's α being 0. A query asks the tree for k′ = 4k
    neighbours by their distance D there, re-ranks them by SV′ and doubles k′ until the
    k-th best is at most the smallest stored a plus the least that α + ‖Δe‖ + ‖Δu‖² can be
    at the k′-th distance D: D without u (α + ‖Δe‖ ≥ √(α² + ‖Δe‖²)), min(D, D²/λ²) with it
    (a sum r + ‖Δu‖² with r² + λ²‖Δu‖² = D² is least at an end). Putting α in the tree
    keeps states whose a is large out of the first candidates. No state left out can then
    beat it: the answer is the exact k nearest under SV′ (ties aside), what a brute-force
    pass over :class:`EmbeddingCache` gives. A growing tree or roadmap uses that pass
    instead (:class:`EmbeddingDistance`): the kd-tree is static.

    Args:
        model: an :class:`~sv_planning.learn.embed_model.EmbedModel`.
        states: the stored configurations (n, dof).
        u_weight: λ, the weight of u in the tree's vectors, in units of √s (the model's
            scale); any λ ≥ 0 gives the exact answer, λ sets how many candidates it takes
            (``python -m benchmarks.embedding.roadmap`` measures the default).

    Raises:
        MetricError: ``model`` is not an EmbedModel, ``states`` has the wrong shape or
            non-finite values, or ``u_weight`` is negative.
    """

    FORMAT = "sv-planning-embedding-index/1"

    def __init__(self, model, states, u_weight: float = 0.25, *, _phi=None):
        from scipy.spatial import cKDTree

        from ..learn.embed_model import EmbedModel

        if not isinstance(model, EmbedModel):
            raise MetricError(f"EmbeddingIndex needs an EmbedModel, got {type(model).__name__}")
        Q = np.asarray(states, dtype=np.float64)
        if Q.ndim != 2 or Q.shape[1] != model.dof or len(Q) == 0:
            raise MetricError(f"states must have shape (n >= 1, {model.dof}), got {Q.shape}")
        if not np.isfinite(Q).all():
            raise MetricError("states hold NaN or infinite values")
        self.model = model
        self.states = np.ascontiguousarray(Q)
        if _phi is None:
            E, a = model.phi(self.states)
        else:
            E, a = _phi
        self.vectors = np.ascontiguousarray(E, dtype=np.float32)
        self.a = np.ascontiguousarray(a, dtype=np.float64)
        self._a_min = float(self.a.min())
        number = isinstance(u_weight, (int, float, np.floating)) and not isinstance(u_weight, bool)
        if not (number and np.isfinite(u_weight) and u_weight >= 0):
            raise MetricError(f"u_weight must be a number >= 0, got {u_weight!r}")
        self.u_weight = float(u_weight)
        self._lam = self.u_weight * float(np.sqrt(model.scale)) if model.quad else 0.0
        self.tree = cKDTree(self._tree_points(self.vectors, self.a - self._a_min))
        self._cache: EmbeddingCache | None = None  # the brute-force pass's rows, on first use

    def __len__(self) -> int:
        return len(self.states)

    def __repr__(self) -> str:
        return f"EmbeddingIndex({len(self)} states, {self.model!r})"

    def _tree_points(self, E: np.ndarray, rise=None) -> np.ndarray:
        """Rows of E as the tree sees them: [e, λ u, a − min a] (u left out for λ = 0).

        A query's last coordinate is 0 (``rise`` None).
        """
        d = self.model.dim
        parts = [E[:, :d]]
        if self.model.quad and self._lam:
            parts.append(self._lam * E[:, d : d + self.model.quad])
        parts.append(np.zeros((len(E), 1)) if rise is None else np.asarray(rise)[:, None])
        return np.concatenate(parts, 1)

    def _search(self, E: np.ndarray, a_q: np.ndarray, Q: np.ndarray, k: int, workers: int):
        """The k nearest of each row of E (m, d) (φ of states Q): indices, SV′ (m, k), k′ (m,)."""
        n, m = len(self), len(E)
        idx_out = np.empty((m, k), dtype=np.intp)
        sv_out = np.empty((m, k))
        used = np.empty(m, dtype=np.intp)
        todo = np.arange(m)
        kk = min(4 * k, n)
        model, lam = self.model, self._lam
        quad = model.quad
        P = self._tree_points(E)
        while len(todo):
            d, idx = self.tree.query(P[todo], k=kk, workers=workers)
            d, idx = d.reshape(len(todo), kk), idx.reshape(len(todo), kk)
            # SV′ from the vectors; the tree's D bounds what a state left out can score (the
            # coupling terms only add to the metric's square)
            flat = idx.ravel()
            near = np.repeat(todo, kk)
            part = model.sv_rows(self.vectors[flat], 0.0, self.states[flat],
                                 E[near], 0.0, Q[near]).reshape(d.shape)  # fmt: skip
            far = d[:, -1]
            bound = np.minimum(far, far**2 / lam**2) if quad and lam else far
            score = self.a[idx] + part
            best = np.argsort(score, axis=1, kind="stable")[:, :k]
            top = np.take_along_axis(score, best, 1)
            done = (top[:, -1] <= bound + self._a_min) | (kk == n)
            rows = todo[done]
            idx_out[rows] = np.take_along_axis(idx, best, 1)[done]
            sv_out[rows] = top[done] + a_q[rows, None]
            used[rows] = kk
            todo = todo[~done]
            kk = min(2 * kk, n)
        return idx_out, sv_out, used

    def nearest(self, q, k: int = 10, workers: int = 1, method: str = "auto"):
        """The ``k`` stored states nearest to ``q`` (dof,) or to each row of ``q`` (m, dof).

        Args:
            q: the query configuration(s).
            k: how many.
            workers: threads of the kd-tree's query.
            method: ``"kdtree"``, ``"brute"`` (a pass over every stored state, as
                :class:`EmbeddingDistance` makes, its best candidates re-scored in float64)
                or ``"auto"``: the pass below :data:`BRUTE_BELOW` stored states, where it is
                the faster (docs/learning.md), the tree from there on. All give the exact k
                nearest (ties aside).

        Returns:
            ``(indices, sv)``: (k,) or (m, k) indices into :attr:`states`, nearest first,
            and their SV′ from ``q`` in m³.

        Raises:
            MetricError: a bad ``k``, ``method``, or a query of the wrong shape or with NaN.
        """
        if method not in ("auto", "kdtree", "brute"):
            raise MetricError(f"method must be 'auto', 'kdtree' or 'brute', got {method!r}")
        Q = np.asarray(q, dtype=np.float64)
        one = Q.ndim == 1
        Q = Q[None] if one else Q
        if Q.ndim != 2 or Q.shape[1] != self.model.dof or not np.isfinite(Q).all():
            raise MetricError(
                f"q must be finite with shape ({self.model.dof},) or (m, {self.model.dof}), "
                f"got {np.shape(q)}"
            )
        k = self._check_k(k)
        E, a = self.model.phi(Q)
        if method == "brute" or (method == "auto" and len(self) < BRUTE_BELOW):
            idx, sv = self._brute(E, a.astype(np.float64), Q, k)
        else:
            idx, sv, _ = self._search(E, a.astype(np.float64), Q, k, workers)
        return (idx[0], sv[0]) if one else (idx, sv)

    def _brute(self, E: np.ndarray, a_q: np.ndarray, Q: np.ndarray, k: int):
        """The k nearest of each row of E (φ of states Q) by a pass over every stored state."""
        model = self.model
        if self._cache is None:
            self._cache = EmbeddingCache(model.dim, len(self), model.quad, model.coupled)
            self._cache.append(self.vectors, self.a.astype(np.float32), self.states)
        n = len(self)
        wide = min(n, k + BRUTE_MARGIN)
        idx_out = np.empty((len(E), k), dtype=np.intp)
        sv_out = np.empty((len(E), k))
        none = np.empty((0, model.dof))
        for i in range(len(E)):
            # the planners' C pass (φ of the query again, in C): float32, so keep a margin
            rough = self._cache.append_and_query(model, np.ascontiguousarray(Q[i]), none)
            cand = np.argpartition(rough, wide - 1)[:wide] if wide < n else np.arange(n)
            score = model.sv_rows(self.vectors[cand], self.a[cand], self.states[cand],
                                  E[i : i + 1], 0.0, Q[i : i + 1])  # fmt: skip
            best = np.argsort(score, kind="stable")[:k]
            idx_out[i], sv_out[i] = cand[best], score[best] + a_q[i]
        return idx_out, sv_out

    def neighbours(self, k: int = 10, workers: int = 1, batch: int = 4096):
        """The k nearest other stored states of every stored state: a roadmap's edges.

        Returns:
            ``(indices, sv)``: (n, k) arrays, row i the k states nearest to state i (itself
            left out), nearest first, and the SV′ of each edge.
        """
        k = self._check_k(k, others=True)
        n = len(self)
        idx_out = np.empty((n, k), dtype=np.intp)
        sv_out = np.empty((n, k))
        for lo in range(0, n, batch):
            hi = min(n, lo + batch)
            idx, sv, _ = self._search(
                self.vectors[lo:hi], self.a[lo:hi], self.states[lo:hi], k + 1, workers
            )
            # drop each state itself (its own SV′, 2 a, is its smallest unless tied)
            own = idx == np.arange(lo, hi)[:, None]
            keep = ~own
            keep[~own.any(1), -1] = False  # itself not found: drop the farthest instead
            idx_out[lo:hi] = idx[keep].reshape(hi - lo, k)
            sv_out[lo:hi] = sv[keep].reshape(hi - lo, k)
        return idx_out, sv_out

    def _check_k(self, k, others: bool = False) -> int:
        n = len(self) - (1 if others else 0)
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 1 <= k <= n:
            raise MetricError(f"k must be an integer in 1..{n}, got {k!r}")
        return int(k)

    # -- files
    def save(self, path) -> None:
        """Write the states, φ and the model's identity to ``path`` (.npz, no pickles).

        Written to ``path`` + ``.partial`` and renamed, so an existing file is replaced
        only by a complete one.
        """
        import json
        import os
        from pathlib import Path

        path = Path(path)
        tmp = path.with_name(path.name + ".partial")
        meta = {"format": self.FORMAT, "robot": self.model.robot_name,
                "model": self.model.serving_digest(), "n": len(self)}  # fmt: skip
        with open(tmp, "wb") as f:
            np.savez(f, states=self.states, vectors=self.vectors, a=self.a,
                     meta=np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8))  # fmt: skip
        os.replace(tmp, path)

    @classmethod
    def load(cls, path, model, u_weight: float = 0.25) -> EmbeddingIndex:
        """Read an index written by :meth:`save`; ``model`` must be the one that wrote it.

        ``u_weight``: as for the constructor (the tree is rebuilt).

        Raises:
            MetricError: a missing, corrupt or foreign file, or one written with another
                model (φ would not match).
        """
        import json
        import zipfile

        try:
            with np.load(path, allow_pickle=False) as z:
                meta = json.loads(bytes(z["meta"]).decode())
                states, vectors, a = z["states"], z["vectors"], z["a"]
        except (OSError, KeyError, ValueError, zipfile.BadZipFile, EOFError) as exc:
            raise MetricError(f"{path}: not a readable embedding index ({exc})") from exc
        if not isinstance(meta, dict) or meta.get("format") != cls.FORMAT:
            raise MetricError(f"{path}: not an embedding index (format {meta!r})")
        from ..learn.embed_model import EmbedModel

        if not isinstance(model, EmbedModel):
            raise MetricError(f"EmbeddingIndex needs an EmbedModel, got {type(model).__name__}")
        if meta.get("robot") != model.robot_name or (meta.get("model") != model.serving_digest()):
            raise MetricError(
                f"{path} was written with another embedding model (robot {meta.get('robot')!r}); "
                "rebuild it with this one"
            )
        if not (len(states) == len(vectors) == len(a) == meta.get("n")):
            raise MetricError(f"{path}: arrays of different lengths")
        return cls(model, states, u_weight, _phi=(vectors, a))
