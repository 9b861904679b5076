"""EmbeddingDistance: cached φ per planner node, and every planner with it."""

import gc
import weakref

import numpy as np
import pytest
import torch
from ompl import base as ob
from planning_helpers import toy_setup, toy_wall_hits

from sv_planning.errors import MetricError
from sv_planning.learn import (
    CheckpointError,
    EmbedArchitecture,
    EmbedModel,
    EmbedNet,
    load_pretrained,
)
from sv_planning.planning import (
    EmbeddingDistance,
    PrefilterDistance,
    Tree,
    embedding,
    make_planner,
    register_metric,
    solution_path,
)


def toy_embedding(dof=2, seed=0, name="toy", dim=4, quad=0, fourier=0, coupling=0, frame=0):
    """A random embedding; with ``fourier`` waves or a ``frame``, coordinate 0 is shift
    invariant."""
    torch.manual_seed(seed)
    lower, upper = [-1.0] * dof, [1.0] * dof
    arch = EmbedArchitecture(
        dof, (16, 16), dim, quad=quad, fourier=fourier, coupling=coupling, frame=frame,
        invariant=(0,) if fourier or frame else (),
    )  # fmt: skip
    net = EmbedNet(arch, lower, upper, 0.1)
    meta = {"robot": {"name": name, "dof": dof, "lower": lower, "upper": upper}}
    return EmbedModel(net, meta)


# (d, r, K, C, F): the metric alone; both parts in whole AVX2 blocks of eight; parts that
# are not; waves in the metric (d + 2K = 8 and 5); coupling terms: G alone (C = 2; C = 5, a
# block of four rows and one more), G and the frame H, H alone
SIZES = [(4, 0, 0, 0, 0), (8, 8, 0, 0, 0), (5, 3, 0, 0, 0), (4, 8, 2, 0, 0), (3, 3, 1, 0, 0),
         (4, 3, 0, 2, 0), (8, 8, 0, 5, 0), (3, 3, 1, 4, 2), (4, 0, 0, 0, 3)]  # fmt: skip


@pytest.mark.parametrize("dim,quad,fourier,coupling,frame", SIZES)
def test_cached_query_equals_the_uncached_one_and_the_model(dim, quad, fourier, coupling, frame):
    model = toy_embedding(dim=dim, quad=quad, fourier=fourier, coupling=coupling, frame=frame)
    metric = EmbeddingDistance(model)
    rng = np.random.default_rng(0)
    tree = Tree(2, capacity=4)  # grows past its capacity below
    for _ in range(37):
        tree.add(rng.uniform(-1, 1, 2))
    q = rng.uniform(-1, 1, 2)
    cached = metric.node_distances(q, tree)
    assert len(metric.cache(tree)) == 37
    assert cached == pytest.approx(metric.distances(q, tree.states), rel=1e-6)
    assert cached == pytest.approx(metric.model.predict(q, tree.states), rel=1e-4)
    idx = np.array([3, 0, 30])
    assert metric.node_distances(q, tree, idx) == pytest.approx(cached[idx], rel=1e-6)


@pytest.mark.parametrize("dim,quad,fourier,coupling,frame", SIZES)
def test_one_call_query_is_the_numpy_pass_for_every_layout(
    dim, quad, fourier, coupling, frame, monkeypatch
):
    """The C call (φ of the query and the new nodes, the append, the pass) against φ through
    numpy and EmbeddingCache.query, for the metric alone, with the quadratic part and with
    the coupling terms, in the vector lanes and past them (37 rows: four blocks of eight
    and five more)."""
    model = toy_embedding(dof=3, dim=dim, quad=quad, fourier=fourier, seed=2,
                          coupling=coupling, frame=frame)  # fmt: skip
    fast, slow, near = EmbeddingDistance(model), EmbeddingDistance(model), EmbeddingDistance(model)
    rng = np.random.default_rng(3)
    tree = Tree(3, capacity=4)
    for step in range(20):
        for _ in range(int(rng.integers(1, 4))):
            tree.add(rng.uniform(-1, 1, 3))
        q = rng.uniform(-1, 1, 3)
        got = fast.node_distances(q, tree)
        # the tree planners' step: the same C call, its argmin taken there
        assert near.nearest_node(q, tree) == int(np.argmin(got)), step
        monkeypatch.setattr(embedding, "C_ROWS", 0)
        want = slow.node_distances(q, tree)
        monkeypatch.setattr(embedding, "C_ROWS", 16)
        assert got == pytest.approx(want, rel=1e-4, abs=1e-7), step
        assert got == pytest.approx(model.predict(q, tree.states), rel=1e-4, abs=1e-7)
    assert len(tree) >= 37
    assert len(near.cache(tree)) == len(tree) and near.phi_rows == fast.phi_rows
    monkeypatch.setattr(embedding, "C_ROWS", 0)  # past the C call: the argmin of the numpy path
    tree.add(rng.uniform(-1, 1, 3))
    q = rng.uniform(-1, 1, 3)
    assert near.nearest_node(q, tree) == int(np.argmin(slow.node_distances(q, tree)))
    with pytest.raises(MetricError, match="at least one node"):
        near.nearest_node(q, Tree(3))


@pytest.mark.parametrize("quad", [0, 3])
def test_cache_rows_survive_blocks_and_growth(quad):
    # rows live eight to a block, number by number: appends of uneven sizes that cross
    # blocks and outgrow the storage must give back every row as it was added
    model = toy_embedding(dim=5, quad=quad, coupling=2)
    rng = np.random.default_rng(3)
    Q = rng.uniform(-1, 1, (45, 2))
    E, a = model.embed(Q)
    cache = embedding.EmbeddingCache(model.dim, 3, model.quad, model.coupled)
    assert cache.capacity == 8 and cache._F.shape == (1, cache.width, 8)
    for lo, hi in [(0, 3), (3, 12), (12, 13), (13, 45)]:
        cache.append(E[lo:hi], a[lo:hi], Q[lo:hi])
    assert len(cache) == 45 and cache.capacity % 8 == 0 and cache.capacity >= 45
    w = model.dim + model.quad
    np.testing.assert_array_equal(cache.vectors, E[:, :w] - E[0, :w])
    rows = cache.rows()
    assert rows.shape == (45, cache.width)
    np.testing.assert_array_equal(cache.rows(np.array([44, 0, 8, 7])), rows[[44, 0, 8, 7]])
    np.testing.assert_array_equal(cache.a, a)
    d = model.dim
    e = rows[:, :d]
    np.testing.assert_allclose(rows[:, d], np.einsum("ij,ij->i", e, e), rtol=1e-6)
    assert (rows[:, d + 1] == 1.0).all()
    X, GH = cache.blocks
    at = np.arange(45)
    np.testing.assert_array_equal(X[at // 8, :, at % 8], Q.astype(np.float32))
    np.testing.assert_array_equal(GH[at // 8, :, at % 8], E[:, w : w + model.coupled.matrices])
    q = np.array([0.3, -0.1])
    Eq, aq = model.embed(q)
    exact = model.sv_rows(Eq, aq, q[None], E, a, Q)
    np.testing.assert_allclose(cache.query(Eq[0], aq[0], q=q), exact, rtol=1e-4, atol=1e-7)


def test_cache_grows_with_the_nodes_and_resets_on_clear():
    metric = EmbeddingDistance(toy_embedding())
    rng = np.random.default_rng(1)
    tree = Tree(2)
    tree.add(rng.uniform(-1, 1, 2))
    metric.node_distances(np.zeros(2), tree)
    assert len(metric.cache(tree)) == 1
    for _ in range(5):
        tree.add(rng.uniform(-1, 1, 2))
    rows = metric.phi_rows
    metric.node_distances(np.zeros(2), tree)
    assert len(metric.cache(tree)) == 6
    assert metric.phi_rows - rows == 6  # the query and the five new nodes, once
    metric.node_distances(np.ones(2) * 0.5, tree)
    assert metric.phi_rows - rows == 7  # nothing new: the query state alone
    tree.clear()
    for _ in range(6):  # as many nodes as before, but other ones
        tree.add(rng.uniform(-1, 1, 2))
    d = metric.node_distances(np.zeros(2), tree)
    assert d == pytest.approx(metric.distances(np.zeros(2), tree.states), rel=1e-6)
    assert metric.cache(tree).generation == tree.generation


def test_each_node_array_keeps_its_own_cache_and_drops_it_with_the_array():
    # RRT-Connect asks two trees in turn: the metric's shortcut to the last array asked
    # must never hand one tree's cache to the other, nor keep a dropped tree's cache alive
    metric = EmbeddingDistance(toy_embedding())
    rng = np.random.default_rng(2)
    a, b = Tree(2), Tree(2)
    for _ in range(4):
        a.add(rng.uniform(-1, 1, 2))
    for _ in range(7):
        b.add(rng.uniform(-1, 1, 2))
    q = np.array([0.1, -0.2])
    for tree in (a, b, a, b, b, a):
        assert metric.node_distances(q, tree) == pytest.approx(
            metric.distances(q, tree.states), rel=1e-6
        )
        assert metric.nearest_node(q, tree) == int(np.argmin(metric.distances(q, tree.states)))
    assert len(metric.cache(a)) == 4 and len(metric.cache(b)) == 7
    gone = weakref.ref(metric.cache(b))
    del b, tree
    gc.collect()
    assert gone() is None  # the cache went with its array
    assert len(metric.cache(a)) == 4


def test_needs_an_embedding_model_for_the_robot(lshape):
    with pytest.raises(MetricError, match="EmbedModel"):
        EmbeddingDistance(load_pretrained("lshape", "fast"))
    with pytest.raises(CheckpointError, match="toy"):
        EmbeddingDistance(toy_embedding(6), robot=lshape)


PLANNERS = ["prm", "prmcomponents", "lazyprm", "lazyprmheaviest", "rrt", "rrtconnect",
            "rrtconnectbackoff"]  # fmt: skip


@pytest.mark.parametrize("name", PLANNERS)
def test_every_planner_solves_with_the_embedding_and_caches_its_nodes(name, by_count):
    ss = toy_setup()
    metric = EmbeddingDistance(toy_embedding())
    planner = register_metric(ss, metric, name, seed=2)
    assert planner.getName().endswith("[embedding]") or "embedding" in planner.getName()
    assert ss.solve(5.0).getStatus() == ob.PlannerStatus.EXACT_SOLUTION
    path = solution_path(ss, 2)
    assert path[0] == pytest.approx([-0.5, 0]) and path[-1] == pytest.approx([0.5, 0])
    assert toy_wall_hits(path) == 0
    arrays = [getattr(planner, a) for a in ("roadmap", "tree", "start_tree", "goal_tree")
              if hasattr(planner, a)]  # fmt: skip
    nodes = sum(len(a) for a in arrays)
    cached = sum(len(metric.cache(a)) for a in arrays)
    assert nodes >= 2 and cached >= nodes - len(arrays)  # all but the last added per array
    assert metric.phi_rows <= planner.counters["metric_calls"] + nodes
    planner.clear()
    assert all(len(a) == 0 for a in arrays)
    arrays[0].add(np.array([0.9, 0.9]))  # a new run: the cache holds the new nodes only
    metric.node_distances(np.zeros(2), arrays[0])
    assert len(metric.cache(arrays[0])) == 1


def test_prefilter_with_an_embedding_first_stage_keeps_the_network_order(rng):
    net = load_pretrained("panda", "fast")
    emb = load_pretrained("panda", "embed")
    metric = PrefilterDistance(net, width=60, embedding=emb)
    assert isinstance(metric.prefilter, EmbeddingDistance)
    tree = Tree(7)
    lo, hi = net.lower, net.upper
    for q in rng.uniform(lo, hi, size=(400, 7)):
        tree.add(q)
    q = rng.uniform(lo, hi)
    d = metric.node_distances(q, tree)
    assert np.isfinite(d).sum() == 60
    assert d[np.isfinite(d)] == pytest.approx(net.predict(q, tree.states[np.isfinite(d)]))
    assert d == pytest.approx(metric.distances(q, tree.states))
    with pytest.raises(MetricError, match="embedding is for"):
        PrefilterDistance(net, embedding=load_pretrained("iiwa14", "embed"))


def test_make_planner_takes_the_embedding_metric():
    p = make_planner("rrt", toy_setup().getSpaceInformation(), EmbeddingDistance(toy_embedding()))
    assert "embedding" in p.getName()


@pytest.mark.parametrize("robot_name", ["lshape", "panda"])
def test_the_one_call_query_agrees_with_the_numpy_path(robot_name, monkeypatch):
    """A planner's query in one C call (φ of the query and the new nodes, the append, the
    pass) gives what φ through numpy and EmbeddingCache.query give, query by query."""
    from sv_planning import load_robot

    robot = load_robot(robot_name)
    model = load_pretrained(robot, "embed")
    fast, slow = EmbeddingDistance(model, robot), EmbeddingDistance(model, robot)
    rng = np.random.default_rng(4)
    tree = Tree(robot.dof, capacity=8)  # the C path grows the cache too
    calls = []
    real = embedding.EmbeddingCache.append_and_query

    def counted(self, model, q, new, nearest=False):
        calls.append(1 + len(new))
        return real(self, model, q, new, nearest)

    monkeypatch.setattr(embedding.EmbeddingCache, "append_and_query", counted)
    for step in range(40):
        for _ in range(int(rng.integers(0, 5))):  # 0-4 new nodes per query, as a tree grows
            tree.add(robot.sample_uniform(1, rng)[0])
        if len(tree) == 0:
            continue
        q = robot.sample_uniform(1, rng)[0]
        got = fast.node_distances(q, tree)
        monkeypatch.setattr(embedding, "C_ROWS", 0)  # the numpy path for the reference
        want = slow.node_distances(q, tree)
        monkeypatch.setattr(embedding, "C_ROWS", 16)
        assert got == pytest.approx(want, rel=1e-4), step
        assert got == pytest.approx(model.predict(q, tree.states), rel=1e-3)
    assert len(calls) >= 35 and max(calls) <= 5  # the C path served the queries
    assert len(fast.cache(tree)) == len(tree) and fast.phi_rows == slow.phi_rows


# ---------------------------------------------------------------------------- EmbeddingIndex


def _brute_nearest(model, q, states, k):
    sv = model.predict(q, states)
    order = np.argsort(sv, kind="stable")[:k]
    return order, sv[order]


@pytest.mark.parametrize(
    "quad,u_weight,fourier,coupling",
    [(0, 0.5, 0, 0), (3, 0.5, 0, 0), (3, 0.0, 0, 0), (3, 4.0, 0, 0), (3, 0.5, 2, 0),
     (3, 0.5, 2, 4)],
)  # fmt: skip
def test_index_nearest_is_the_brute_force_k_nearest(quad, u_weight, fourier, coupling):
    """The kd-tree's answer, with its widening k′, is the exact k nearest under SV′: the same
    sets as sorting every stored state's predicted SV′. The toy model's a terms vary enough
    that a k′ of 4k is too few for some queries, so the widening is exercised too. The
    coupling terms only add to SV′, so the tree's bound holds with them."""
    from sv_planning.planning import EmbeddingIndex

    model = toy_embedding(dof=3, seed=5, quad=quad, fourier=fourier, coupling=coupling,
                          frame=2 if coupling else 0)  # fmt: skip
    rng = np.random.default_rng(5)
    states = rng.uniform(-1, 1, (600, 3))
    index = EmbeddingIndex(model, states, u_weight)
    queries = rng.uniform(-1, 1, (40, 3))
    idx, sv = index.nearest(queries, k=7)
    for q, got, got_sv in zip(queries, idx, sv):
        want, want_sv = _brute_nearest(model, q, states, 7)
        assert set(got.tolist()) == set(want.tolist())
        assert got_sv == pytest.approx(want_sv, rel=1e-4)
        assert np.all(np.diff(got_sv) >= 0)
    for method in ("kdtree", "brute"):  # "auto" took the pass: 600 states
        m_idx, m_sv = index.nearest(queries, k=7, method=method)
        assert m_idx.tolist() == idx.tolist() and m_sv == pytest.approx(sv, rel=1e-7)
    _, _, used = index._search(*model.phi(queries), queries, 7, 1)
    assert used.max() > 28  # some queries needed k′ doubled
    if not quad:
        assert used.min() == 28
    one, one_sv = index.nearest(queries[0], k=7)
    assert one.tolist() == idx[0].tolist() and one_sv == pytest.approx(sv[0])


def test_index_neighbours_leave_each_state_out():
    from sv_planning.planning import EmbeddingIndex

    model = toy_embedding(dof=2, seed=3)
    states = np.random.default_rng(6).uniform(-1, 1, (200, 2))
    idx, sv = EmbeddingIndex(model, states).neighbours(k=5, batch=64)  # several batches
    assert idx.shape == sv.shape == (200, 5)
    for i in (0, 63, 64, 199):
        others = np.delete(np.arange(200), i)
        want, want_sv = _brute_nearest(model, states[i], states[others], 5)
        assert set(idx[i].tolist()) == set(others[want].tolist())
        assert i not in idx[i]
        assert sv[i] == pytest.approx(want_sv, rel=1e-4)


def test_index_refuses_a_bad_u_weight():
    from sv_planning.planning import EmbeddingIndex

    model = toy_embedding(dof=2, quad=2)
    states = np.random.default_rng(8).uniform(-1, 1, (20, 2))
    for bad in (-1.0, float("nan"), "0.5", True):
        with pytest.raises(MetricError, match="u_weight"):
            EmbeddingIndex(model, states, bad)
    with pytest.raises(MetricError, match="method"):
        EmbeddingIndex(model, states).nearest(states[0], 3, method="ball")


def test_index_auto_method_passes_below_the_threshold_and_asks_the_tree_above(monkeypatch):
    from sv_planning.planning import EmbeddingIndex, embedding

    index = EmbeddingIndex(
        toy_embedding(dof=2, quad=2), np.random.default_rng(9).uniform(-1, 1, (50, 2))
    )
    calls = []
    real_brute, real_search = index._brute, index._search
    monkeypatch.setattr(index, "_brute", lambda *a: calls.append("brute") or real_brute(*a))
    monkeypatch.setattr(index, "_search", lambda *a: calls.append("tree") or real_search(*a))
    index.nearest(np.zeros(2), 3)
    monkeypatch.setattr(embedding, "BRUTE_BELOW", 50)
    index.nearest(np.zeros(2), 3)
    assert calls == ["brute", "tree"]


def test_index_round_trip_and_refusals(tmp_path, monkeypatch):
    from sv_planning.planning import EmbeddingIndex

    model = toy_embedding(dof=2, seed=4)
    states = np.random.default_rng(7).uniform(-1, 1, (50, 2))
    index = EmbeddingIndex(model, states)
    path = tmp_path / "roadmap.npz"
    index.save(path)
    back = EmbeddingIndex.load(path, model)
    q = np.array([0.1, -0.2])
    assert back.nearest(q, 5)[0].tolist() == index.nearest(q, 5)[0].tolist()
    assert np.array_equal(back.states, states)
    with pytest.raises(MetricError, match="another embedding model"):
        EmbeddingIndex.load(path, toy_embedding(dof=2, seed=5))  # same robot, other weights
    with pytest.raises(MetricError, match="another embedding model"):
        EmbeddingIndex.load(path, toy_embedding(dof=2, seed=4, name="other"))
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip file")
    with pytest.raises(MetricError, match="not a readable"):
        EmbeddingIndex.load(bad, model)
    with pytest.raises(MetricError, match="needs an EmbedModel"):
        EmbeddingIndex.load(path, object())
    with pytest.raises(MetricError, match="not a readable"):
        EmbeddingIndex.load(tmp_path / "missing.npz", model)
    # a failed save leaves the earlier file whole
    saved = path.read_bytes()

    def disk_full(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez", disk_full)
    with pytest.raises(OSError):
        index.save(path)
    assert path.read_bytes() == saved
    with pytest.raises(MetricError, match="shape"):
        EmbeddingIndex(model, np.zeros((4, 3)))
    with pytest.raises(MetricError, match="NaN"):
        EmbeddingIndex(model, np.full((4, 2), np.nan))
    with pytest.raises(MetricError, match="k must be"):
        back.nearest(q, 0)
    with pytest.raises(MetricError, match="k must be"):
        back.neighbours(50)  # 49 others
    with pytest.raises(MetricError, match="shape"):
        back.nearest(np.zeros(3), 2)


@pytest.mark.parametrize("kind", ["int64", "int32", "float32", "list"])
def test_a_query_of_another_type_gets_the_float64_answer(kind):
    """The C query reads its buffer as float64: a query given as integers, float32 or a
    list must be converted first, or it would read other numbers (and find other nodes)."""
    metric = EmbeddingDistance(toy_embedding(dof=2, coupling=2))
    rng = np.random.default_rng(5)
    tree = Tree(2)
    for q in rng.uniform(-1, 1, (40, 2)):
        tree.add(q)
    metric.node_distances(np.zeros(2), tree)  # the nodes cached: each query below embeds itself
    for q in ([1, 0], [0, -1], [-1, 1]):
        want_d = metric.node_distances(np.array(q, dtype=np.float64), tree)
        want_n = metric.nearest_node(np.array(q, dtype=np.float64), tree)
        given = list(q) if kind == "list" else np.array(q, dtype=kind)
        np.testing.assert_array_equal(metric.node_distances(given, tree), want_d)
        assert metric.nearest_node(given, tree) == want_n
        np.testing.assert_array_equal(metric.distances(given, tree.states), metric.distances(
            np.array(q, dtype=np.float64), tree.states))


def test_index_widens_where_the_trees_nearest_are_not_the_nearest_by_sv():
    """A case built so that stopping too soon returns a wrong neighbour. Under SV′ a stored
    state scores α + ‖Δe‖ above the least a (no u, no coupling); the tree ranks it by
    √(α² + ‖Δe‖²). Eight states at α = ‖Δe‖ = 0.7 are the tree's nearest (0.99) but score
    1.4; one state at α = 0, ‖Δe‖ = 1 is the tree's ninth (1.0) and scores 1.0, the
    nearest. The first k′ = 4 candidates hold none of it: only a search that widens while
    its k-th best exceeds the bound finds it."""
    from sv_planning.planning import EmbeddingIndex

    model = toy_embedding(dof=2, seed=3, dim=4)
    q = np.array([0.1, -0.2])
    e_q, a_q = model.phi(q[None])
    dim = e_q.shape[1]
    offsets, alphas = [], []
    for axis in range(4):  # the eight decoys: ±0.7 along each axis, α = 0.7
        for sign in (1.0, -1.0):
            offsets.append(sign * 0.7 * np.eye(dim)[axis])
            alphas.append(0.7)
    offsets.append(np.array([0.0, 0.6, 0.8, 0.0][:dim]))  # the nearest: ‖Δe‖ = 1, α = 0
    alphas.append(0.0)
    rng = np.random.default_rng(0)
    for _ in range(200):  # far fillers, so that widening does not reach every state at once
        v = rng.normal(size=dim)
        offsets.append(5.0 * v / np.linalg.norm(v))
        alphas.append(0.0)
    vectors = (e_q[0] + np.array(offsets)).astype(np.float32)
    a = float(a_q[0]) + np.array(alphas)  # the least stored a equals the query's
    states = rng.uniform(-1, 1, (len(a), 2))
    index = EmbeddingIndex(model, states, _phi=(vectors, a))
    for method in ("kdtree", "brute"):
        idx, sv = index.nearest(q, k=1, method=method)
        assert idx.tolist() == [8], method
    _, _, used = index._search(e_q, a_q.astype(np.float64), q[None], 1, 1)
    assert used[0] >= 9  # it had to widen past the eight decoys
