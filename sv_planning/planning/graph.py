"""Roadmaps and trees held in numpy arrays: preallocated, grown by doubling.

No Python object per node: configurations live in one ``(capacity, dof)`` array, so a
nearest-neighbour query hands ``states`` (a view of the filled rows) to the metric in one
call.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components, dijkstra


class NodeArray:
    """Configurations (n, dof) in a preallocated array that doubles when full."""

    def __init__(self, dof: int, capacity: int = 1024):
        self._q = np.empty((max(1, capacity), dof))
        self.n = 0
        #: bumped by :meth:`clear`: a metric's per-node cache (EmbeddingDistance) built
        #: for an older generation is stale, even if as many nodes have been added since
        self.generation = 0

    def __len__(self) -> int:
        return self.n

    @property
    def capacity(self) -> int:
        """Rows the storage holds before it grows (what a per-node cache may allocate)."""
        return len(self._q)

    @property
    def states(self) -> np.ndarray:
        """The filled rows, (n, dof) (a view: do not keep it across appends)."""
        return self._q[: self.n]

    def add(self, q) -> int:
        """Append one configuration and return its index."""
        if self.n == len(self._q):
            grown = np.empty((2 * len(self._q), self._q.shape[1]))
            grown[: self.n] = self._q
            self._q = grown
        self._q[self.n] = q
        self.n += 1
        return self.n - 1

    def __getitem__(self, i) -> np.ndarray:
        return self._q[: self.n][i]

    def clear(self) -> None:
        """Forget every node (the storage is kept)."""
        self.n = 0
        self.generation += 1


class _IntArray:
    def __init__(self, capacity: int, width: int = 1):
        self._a = np.empty((max(1, capacity), width), dtype=np.int64)
        self.n = 0

    def add(self, *values) -> int:
        if self.n == len(self._a):
            grown = np.empty((2 * len(self._a), self._a.shape[1]), dtype=np.int64)
            grown[: self.n] = self._a
            self._a = grown
        self._a[self.n] = values
        self.n += 1
        return self.n - 1

    @property
    def values(self) -> np.ndarray:
        return self._a[: self.n]


class Tree(NodeArray):
    """A tree of configurations: ``parent[i]`` is the index of node i's parent (-1 at roots)."""

    def __init__(self, dof: int, capacity: int = 1024):
        super().__init__(dof, capacity)
        self._parent = _IntArray(capacity)

    def add(self, q, parent: int = -1) -> int:
        """Append a node under ``parent`` (-1 for a root) and return its index."""
        self._parent.add(parent)
        return super().add(q)

    def parent(self, i: int) -> int:
        """The parent of node ``i`` (-1 for a root)."""
        return int(self._parent.values[i, 0])

    @property
    def parents(self) -> np.ndarray:
        """Parents of all nodes, (n,)."""
        return self._parent.values[:, 0]

    def branch(self, i: int) -> np.ndarray:
        """Configurations from the root down to node ``i``, (m, dof)."""
        idx = []
        while i >= 0:
            idx.append(i)
            i = self.parent(i)
        return self.states[idx[::-1]].copy()

    def clear(self) -> None:
        """Forget every node."""
        super().clear()
        self._parent.n = 0


class Roadmap(NodeArray):
    """An undirected graph of configurations with weighted edges and connected components."""

    def __init__(self, dof: int, capacity: int = 1024):
        super().__init__(dof, capacity)
        self._edges = _IntArray(4 * capacity, 2)
        self._weights = np.empty(4 * max(1, capacity))
        self._component = _IntArray(capacity)

    def add(self, q) -> int:
        """Append a node in a component of its own and return its index."""
        i = super().add(q)
        self._component.add(i)
        return i

    def connect(self, i: int, j: int, weight: float) -> None:
        """Add the edge i–j with ``weight`` and merge the two components."""
        k = self._edges.add(i, j)
        if k == len(self._weights):
            self._weights = np.concatenate([self._weights, np.empty(len(self._weights))])
        self._weights[k] = weight
        root_i, root_j = self.component(i), self.component(j)
        if root_i != root_j:
            self._component.values[max(root_i, root_j), 0] = min(root_i, root_j)

    def component(self, i: int) -> int:
        """The representative of node i's connected component (union-find, path halving)."""
        comp = self._component.values[:, 0]
        while comp[i] != i:
            comp[i] = comp[comp[i]]
            i = int(comp[i])
        return int(i)

    def components(self) -> np.ndarray:
        """The component representative of every node, (n,)."""
        return np.array([self.component(i) for i in range(self.n)], dtype=np.int64)

    @property
    def edges(self) -> np.ndarray:
        """Edges as index pairs, (m, 2)."""
        return self._edges.values

    @property
    def weights(self) -> np.ndarray:
        """Edge weights, (m,)."""
        return self._weights[: self._edges.n]

    def recompute_components(self, usable=None) -> None:
        """Rebuild the components from the edges that ``usable`` (m,) marks (all if None).

        Edges are never deleted; a planner that finds an edge invalid (Lazy PRM) marks it
        and rebuilds the components from the others.
        """
        e = self.edges if usable is None else self.edges[np.asarray(usable, dtype=bool)]
        graph = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(self.n, self.n))
        _, labels = connected_components(graph, directed=False)
        rep = np.full(labels.max() + 1 if self.n else 0, self.n, dtype=np.int64)
        np.minimum.at(rep, labels, np.arange(self.n))
        self._component.values[:, 0] = rep[labels]

    def shortest_path(self, sources, targets, usable=None) -> list[int] | None:
        """Node indices of the lightest path from any of ``sources`` to any of ``targets``.

        Args:
            sources: node indices the path may start from.
            targets: node indices it may end at.
            usable: which edges (m,) the path may use; all when None.
        """
        e, w = self.edges, np.maximum(self.weights, 1e-12)
        if usable is not None:
            usable = np.asarray(usable, dtype=bool)
            e, w = e[usable], w[usable]
        if len(e) == 0:
            return None
        # csgraph treats explicit zeros as missing edges; COO sums repeated entries, and each
        # pair is connected once, so the sum is the weight
        graph = coo_matrix((w, (e[:, 0], e[:, 1])), shape=(self.n, self.n)).tocsr()
        dist, pred, _ = dijkstra(
            graph, directed=False, indices=list(sources), return_predecessors=True, min_only=True
        )
        targets = list(targets)
        best = min(targets, key=lambda t: dist[t])
        if not np.isfinite(dist[best]):
            return None
        path = [best]
        while pred[path[-1]] >= 0:
            path.append(int(pred[path[-1]]))
        return path[::-1]

    def clear(self) -> None:
        """Forget every node and edge."""
        super().clear()
        self._edges.n = 0
        self._component.n = 0
