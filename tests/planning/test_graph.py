import numpy as np
import pytest

from sv_planning.planning import Roadmap


def _chain():
    """0 - 1 - 2 - 3 and a heavy shortcut 0 - 3."""
    rm = Roadmap(1, capacity=2)  # grows past its capacity
    for x in range(4):
        rm.add([float(x)])
    for i, j, w in ((0, 1, 1.0), (1, 2, 1.0), (2, 3, 1.0), (0, 3, 5.0)):
        rm.connect(i, j, w)
    return rm


def test_shortest_path_takes_the_lightest_usable_edges():
    rm = _chain()
    assert rm.shortest_path([0], [3]) == [0, 1, 2, 3]
    usable = np.array([True, False, True, True])  # 1 - 2 is gone: only the shortcut is left
    assert rm.shortest_path([0], [3], usable=usable) == [0, 3]
    assert rm.shortest_path([0], [3], usable=np.array([True, False, True, False])) is None
    assert rm.shortest_path([0], [3], usable=np.zeros(4, bool)) is None


def test_recompute_components_follows_the_usable_edges():
    rm = _chain()
    assert len(set(rm.components())) == 1
    rm.recompute_components(np.array([True, False, True, False]))
    comp = rm.components()
    assert comp[0] == comp[1] != comp[2] == comp[3]
    assert rm.component(1) == 0 and rm.component(3) == 2  # representatives are the least index
    rm.connect(1, 2, 1.0)  # union-find keeps working on the rebuilt components
    assert len(set(rm.components())) == 1
    rm.recompute_components()
    assert len(set(rm.components())) == 1


def _lightest_by_enumeration(n, edges, weights, sources, targets):
    """The least weight of any simple path from sources to targets, by trying every one."""
    best = np.inf
    adjacent = {i: [] for i in range(n)}
    for (i, j), w in zip(edges, weights):
        adjacent[i].append((j, w))
        adjacent[j].append((i, w))

    def walk(i, seen, total):
        nonlocal best
        if i in targets:
            best = min(best, total)
        for j, w in adjacent[i]:
            if j not in seen:
                walk(j, seen | {j}, total + w)

    for s in sources:
        walk(s, {s}, 0.0)
    return best


def test_shortest_path_is_the_lightest_of_all_paths_on_random_graphs():
    rng = np.random.default_rng(4)
    for _ in range(30):
        n = 7
        rm = Roadmap(1)
        for x in range(n):
            rm.add([float(x)])
        pairs = [(i, j) for i in range(n) for j in range(i + 1, n) if rng.random() < 0.4]
        weights = rng.uniform(0.1, 3.0, len(pairs))
        for (i, j), w in zip(pairs, weights):
            rm.connect(i, j, w)
        if not pairs:
            continue
        usable = rng.random(len(pairs)) < 0.8
        sources, targets = [0, 1], {5, 6}
        kept = [p for p, u in zip(pairs, usable) if u]
        least = _lightest_by_enumeration(n, kept, weights[usable], sources, targets)
        path = rm.shortest_path(sources, sorted(targets), usable=usable)
        if not np.isfinite(least):
            assert path is None
            continue
        assert path[0] in sources and path[-1] in targets
        weight = {frozenset(p): w for p, w in zip(kept, weights[usable])}
        steps = [frozenset(e) for e in zip(path[:-1], path[1:])]
        assert all(s in weight for s in steps)  # only usable edges
        assert sum(weight[s] for s in steps) == pytest.approx(least)
