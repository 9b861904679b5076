"""The Metric interface (validation, counters, batching) and its two basic metrics."""

import numpy as np
import pytest
from ompl import base as ob
from planning_helpers import anisotropic_model

from sv_planning.errors import MetricError
from sv_planning.planning import EuclideanDistance, Metric, SVDistance
from sv_planning.planning.graph import NodeArray
from sv_planning.planning.metric import path_sv


class Manhattan(Metric):
    """Only ``_distances``: ``pairwise`` goes through the default one-row-at-a-time path."""

    name = "manhattan"

    def __init__(self, dof):
        super().__init__(dof)
        self.batches = []

    def _distances(self, q, Q):
        self.batches.append(len(Q))
        return np.abs(Q - q).sum(axis=1)


@pytest.mark.parametrize("dof", [0, -1, 2.5, "3", None])
def test_dof_must_be_a_positive_integer(dof):
    with pytest.raises(MetricError, match=f"dof must be a positive integer, got {dof!r}"):
        Manhattan(dof)


def test_dof_one_and_numpy_integers_are_accepted():
    assert Manhattan(1).dof == 1
    m = Manhattan(np.int64(3))
    assert m.dof == 3 and type(m.dof) is int
    assert (m.calls, m.seconds) == (0, 0.0)


def test_reprs():
    assert repr(Manhattan(2)) == "Manhattan(dof=2)"
    assert repr(EuclideanDistance(3)) == "EuclideanDistance(dof=3)"
    assert repr(EuclideanDistance(3, [1.0, 1.0, 1.0])) == "EuclideanDistance(dof=3)"
    assert (
        repr(EuclideanDistance(2, [4.0, 0.123456]))
        == "EuclideanDistance(dof=2, weights=[4.0, 0.1235])"
    )
    integers = EuclideanDistance(2, [4, 1])  # read as numbers
    assert repr(integers) == "EuclideanDistance(dof=2, weights=[4.0, 1.0])"
    assert integers.weights.dtype == np.float64
    model = anisotropic_model([1.0, 2.0])
    assert repr(SVDistance(model)) == f"SVDistance({model!r})"


def test_distances_validate_shapes_and_count_batched_calls():
    m = Manhattan(3)
    Q = np.arange(12.0).reshape(4, 3)
    np.testing.assert_array_equal(m.distances([0, 0, 0], Q), [3, 12, 21, 30])
    assert (m.calls, m.batches) == (1, [4])
    assert m.seconds > 0
    before = m.seconds
    m.distances(np.zeros(3), Q[:1])
    assert m.calls == 2 and m.seconds > before
    # no states: nothing to measure, no call
    out = m.distances(np.zeros(3), np.empty((0, 3)))
    assert out.shape == (0,) and (m.calls, m.batches) == (2, [4, 1])
    with pytest.raises(MetricError, match=r"q must have shape \(3,\), got \(2,\)"):
        m.distances([0, 0], Q)
    with pytest.raises(MetricError, match=r"Q must have shape \(n, 3\), got \(3,\)"):
        m.distances(np.zeros(3), np.zeros(3))
    with pytest.raises(MetricError, match=r"Q must have shape \(n, 3\), got \(4, 2\)"):
        m.distances(np.zeros(3), np.zeros((4, 2)))
    assert m.calls == 2


def test_default_pairwise_is_row_by_row_and_one_counted_call():
    m = Manhattan(2)
    A = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]])
    B = np.array([[1.0, 2.0], [1.0, 1.0], [0.0, 0.0]])
    np.testing.assert_array_equal(m.pairwise(A, B), [3.0, 0.0, 2.0])
    assert m.calls == 1 and m.batches == [1, 1, 1]
    assert m.pairwise(np.empty((0, 2)), np.empty((0, 2))).shape == (0,)
    assert m.calls == 1
    with pytest.raises(
        MetricError, match=r"A and B must have the same shape, got \(3, 2\) and \(2, 2\)"
    ):
        m.pairwise(A, B[:2])
    with pytest.raises(MetricError, match=r"B must have shape \(n, 2\)"):
        m.pairwise(A, B[0])


def test_distance_and_path_length():
    m = Manhattan(2)
    d = m.distance([0, 0], [1.0, -2.0])
    assert d == 3.0 and type(d) is float
    with pytest.raises(MetricError, match=r"b must have shape \(2,\)"):
        m.distance([0, 0], [1.0])
    with pytest.raises(MetricError, match=r"a must have shape \(2,\)"):
        m.distance([0], [1.0, 1.0])
    W = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 2.0], [0.0, 0.0]])
    m.reset_counters()
    length = m.path_length(W)
    assert length == 6.0 and type(length) is float and m.calls == 1
    assert m.path_length(W[:1]) == 0.0 and m.path_length(np.empty((0, 2))) == 0.0
    assert m.path_length(W[:2]) == 1.0
    with pytest.raises(MetricError, match="waypoints must have shape"):
        m.path_length(np.zeros(2))


def test_ompl_states_and_their_errors():
    space = ob.RealVectorStateSpace(3)
    a, b = space.allocState(), space.allocState()
    for i, (x, y) in enumerate(zip((0.0, 1.0, 2.0), (1.0, 3.0, 2.0))):
        a[i], b[i] = x, y
    assert Manhattan(3).distance(a, b) == 3.0
    assert EuclideanDistance(3).distance(b, a) == pytest.approx(np.sqrt(5.0))
    so2 = ob.SO2StateSpace()
    s = so2.allocState()
    with pytest.raises(MetricError, match="a: cannot read a plain ob.State"):
        Manhattan(1).distance(s, [0.0])


def test_node_distances_measure_the_planners_nodes():
    m = Manhattan(2)
    nodes = NodeArray(2)
    for q in ([0.0, 0.0], [1.0, 0.0], [0.0, 3.0]):
        nodes.add(q)
    np.testing.assert_array_equal(m.node_distances([0, 0], nodes), [0.0, 1.0, 3.0])
    np.testing.assert_array_equal(m.node_distances([0, 0], nodes, np.array([2, 0])), [3.0, 0.0])
    assert m.calls == 2
    # a tree planner's query: the first nearest node
    assert m.nearest_node([0.9, 2.0], nodes) == 2 and m.nearest_node([0.5, 0.0], nodes) == 0
    with pytest.raises(MetricError, match="at least one node"):
        m.nearest_node([0, 0], NodeArray(2))


def test_check_dof_names_what_it_checks():
    m = EuclideanDistance(4)
    m.check_dof(4)
    m.check_dof(np.int64(4))
    with pytest.raises(
        MetricError, match="EuclideanDistance is for 4-dimensional configurations, the robot has 3"
    ):
        m.check_dof(3, "the robot")
    with pytest.raises(MetricError, match="the state space has 5"):
        m.check_dof(5)


@pytest.mark.parametrize(
    "weights",
    [[1.0, 1.0], [1.0, -1.0, 1.0], [0.0, 0.0, 0.0], [1.0, np.nan, 1.0], [1.0, np.inf, 1.0]],
)
def test_bad_weights(weights):
    with pytest.raises(
        MetricError, match=r"weights must be 3 finite non-negative numbers, not all zero"
    ):
        EuclideanDistance(3, weights)


def test_weighted_euclidean_by_hand(lshape):
    w = EuclideanDistance(3, [4.0, 0.0, 1.0])
    assert not w._unit
    Q = np.array([[1.0, 5.0, 1.0], [0.0, 0.0, 2.0], [-1.0, 1.0, 0.0]])
    np.testing.assert_allclose(w.distances(np.zeros(3), Q), [np.sqrt(5.0), 2.0, 2.0])
    A = np.array([[1.0, 0.0, 0.0], [0.0, 7.0, 3.0]])
    B = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    np.testing.assert_allclose(w.pairwise(A, B), [2.0, 3.0])
    np.testing.assert_allclose(w.weights, [4.0, 0.0, 1.0])
    unit = EuclideanDistance(2)
    np.testing.assert_allclose(
        unit.pairwise([[1.0, 1.0], [0.0, 0.0]], [[4.0, 5.0], [0.0, 2.0]]), [5.0, 2.0]
    )
    np.testing.assert_array_equal(unit.weights, [1.0, 1.0])
    by_robot = EuclideanDistance(lshape)
    assert by_robot.dof == lshape.dof == 6
    assert by_robot.distance(np.zeros(6), np.full(6, 0.5)) == pytest.approx(np.sqrt(1.5))


def test_sv_distance_and_path_sv_against_the_closed_form():
    # SV′(a, b) = 0.01 + Σ c_i |b_i - a_i| / r_i, with r = 1 (bounds ±1)
    model = anisotropic_model([2.0, 0.5])
    m = SVDistance(model)
    assert m.name == "sv" and m.dof == 2 and m.model is model
    Q = np.array([[0.5, 0.0], [0.0, 0.4], [0.2, -0.2]])
    exact = [0.01 + 1.0, 0.01 + 0.2, 0.01 + 0.4 + 0.1]
    np.testing.assert_allclose(m.distances([0, 0], Q), exact, rtol=1e-5)
    np.testing.assert_allclose(m.pairwise(np.zeros((3, 2)), Q), exact, rtol=1e-5)
    W = np.array([[0.0, 0.0], [0.5, 0.0], [0.5, 0.4]])
    assert m.path_length(W) == pytest.approx(0.01 + 1.0 + 0.01 + 0.2, rel=1e-5)
    assert path_sv(model, W) == pytest.approx(0.01 + 1.0 + 0.01 + 0.2, rel=1e-5)
    assert type(path_sv(model, W)) is float
    assert path_sv(model, W[:1]) == 0.0 and path_sv(model, [0.0, 0.0]) == 0.0
    assert path_sv(model, W[:2].tolist()) == pytest.approx(1.01, rel=1e-5)


class _Clock:
    """A stand-in for time.perf_counter that advances one second a reading."""

    def __init__(self):
        self.now = 100.0

    def __call__(self):
        self.now += 1.0
        return self.now


def test_seconds_add_up_the_time_of_every_call(monkeypatch):
    import sv_planning.planning.metric as metric_mod

    monkeypatch.setattr(metric_mod.time, "perf_counter", _Clock())
    m = Manhattan(2)
    m.distances(np.zeros(2), np.ones((3, 2)))
    m.distances(np.zeros(2), np.ones((1, 2)))
    assert (m.calls, m.seconds) == (2, 2.0)  # one reading before, one after each call
    m.pairwise(np.zeros((2, 2)), np.ones((2, 2)))
    m.pairwise(np.zeros((1, 2)), np.ones((1, 2)))
    assert (m.calls, m.seconds) == (4, 4.0)
    m.reset_counters()
    assert (m.calls, m.seconds) == (0, 0.0)


def test_pairwise_of_one_row_and_argument_names():
    m = EuclideanDistance(2)
    np.testing.assert_allclose(m.pairwise([[0.0, 0.0]], [[3.0, 4.0]]), [5.0])
    with pytest.raises(MetricError, match=r"^A must have shape \(n, 2\), got \(2,\)$"):
        m.pairwise([0.0, 0.0], [[3.0, 4.0]])
    with pytest.raises(MetricError, match=r"^B must have shape \(n, 2\), got \(1, 3\)$"):
        m.pairwise([[0.0, 0.0]], [[3.0, 4.0, 0.0]])


def test_boolean_and_integer_configurations_are_read_as_numbers():
    m = EuclideanDistance(2)
    np.testing.assert_allclose(
        m.pairwise(np.array([[True, False]]), np.array([[False, False]])), [1.0]
    )
    np.testing.assert_allclose(m.distances([0, 0], [[3, 4]]), [5.0])


def test_plain_state_message_says_what_to_pass():
    s = ob.SO2StateSpace().allocState()
    with pytest.raises(
        MetricError,
        match=r"^q: cannot read a plain ob.State; pass a numpy array \(see StateConverter.to_array\)$",
    ):
        Manhattan(1).distances(s, [[0.0]])


def test_sv_distance_names_what_it_got():
    with pytest.raises(MetricError, match="SVDistance needs an SVModel, got str"):
        SVDistance("model.safetensors")
