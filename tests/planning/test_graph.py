import numpy as np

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
