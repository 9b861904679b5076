"""The accuracy measures of sv_planning.learn.metrics against values worked out by hand."""

import math

import numpy as np
import pytest

from sv_planning.learn.metrics import (
    euclidean,
    neighbour_hits,
    neighbour_recall,
    paired_recall,
    regression_metrics,
)


def test_regression_metrics_by_hand():
    sv = [1.0, 2.0, 3.0, 4.0]
    pred = [1.5, 2.0, 2.0, 5.0]  # errors 0.5, 0, -1, 1
    m = regression_metrics(sv, pred)
    assert set(m) == {"rows", "mae", "mre", "r2", "spearman"}
    assert m["rows"] == 4 and isinstance(m["rows"], int)
    assert m["mae"] == pytest.approx(2.5 / 4, rel=1e-12)
    assert m["mre"] == pytest.approx((0.5 / 1 + 0 + 1 / 3 + 1 / 4) / 4, rel=1e-12)
    # residual sum of squares 2.25 against a total of 5 about the mean 2.5
    assert m["r2"] == pytest.approx(1 - 2.25 / 5, rel=1e-12)
    # Pearson correlation of the ranks (1, 2, 3, 4) and (1, 2.5, 2.5, 4): 4.5 / sqrt(5 * 4.5)
    assert m["spearman"] == pytest.approx(math.sqrt(0.9), rel=1e-12)
    assert all(type(v) in (int, float) for v in m.values())


@pytest.mark.filterwarnings("ignore:An input array is constant")
def test_regression_metrics_of_a_perfect_and_a_reversed_prediction():
    sv = np.array([0.1, 0.4, 0.2, 0.8])
    perfect = regression_metrics(sv, sv)
    assert (perfect["mae"], perfect["mre"], perfect["r2"]) == (0.0, 0.0, 1.0)
    assert perfect["spearman"] == pytest.approx(1.0)
    reversed_ = regression_metrics(sv, 1.0 - sv)
    assert reversed_["spearman"] == pytest.approx(-1.0)
    # the error is relative to the true value, not to the prediction
    assert regression_metrics([2.0], [3.0])["mre"] == pytest.approx(0.5)
    assert regression_metrics([2.0, 2.0], [1.0, 3.0])["mae"] == pytest.approx(1.0)


@pytest.mark.filterwarnings("ignore:An input array is constant")
def test_r2_of_constant_labels_is_nan():
    m = regression_metrics([0.5, 0.5, 0.5], [0.4, 0.5, 0.7])
    assert math.isnan(m["r2"])
    assert m["mae"] == pytest.approx(0.1)
    # a total sum of squares below one still gives a number
    small = regression_metrics([0.1, 0.2, 0.3], [0.1, 0.2, 0.4])
    assert small["r2"] == pytest.approx(1 - 0.01 / 0.02)


def test_neighbour_recall_counts_shared_neighbours_per_group():
    sv = np.arange(40.0)
    score = sv.copy()
    score[[0, 19]] = score[[19, 0]]  # group 0: its nearest candidate ranked last
    # group 0 finds 9 of its 10 nearest, group 1 all 10
    assert neighbour_recall(sv, score, 20) == pytest.approx((9 + 10) / 20)
    assert neighbour_recall(sv, score, 20, k=5) == pytest.approx((4 + 5) / 10)
    assert neighbour_recall(sv, score, 40) == pytest.approx(9 / 10)  # one group of 40
    assert neighbour_recall(sv, score, 20, k=20) == 1.0  # the whole group
    assert neighbour_recall(sv, sv, 20) == 1.0
    assert neighbour_recall(sv, -sv, 20) == 0.0
    assert isinstance(neighbour_recall(sv, sv, 20), float)


def test_neighbour_hits_per_group_and_the_paired_difference():
    sv = np.arange(60.0)
    worse = sv.copy()
    worse[[0, 19]] = worse[[19, 0]]  # group 0 loses one of its 10
    worse[[40, 59]] = worse[[59, 40]]  # group 2 too
    np.testing.assert_array_equal(neighbour_hits(sv, worse, 20), [9, 10, 9])
    d = paired_recall(sv, worse, sv, 20, resamples=2000)
    assert d["queries"] == 3
    assert d["difference"] == pytest.approx(-2 / 30)  # per query -0.1, 0, -0.1
    assert -0.1 - 1e-12 <= d["low"] <= d["difference"] <= d["high"] <= 1e-12
    assert d["se"] == pytest.approx(np.std([-0.1, 0, -0.1], ddof=1) / math.sqrt(3))
    same = paired_recall(sv, sv, sv, 20)
    assert same["difference"] == same["low"] == same["high"] == same["se"] == 0.0
    # the difference of the two recalls, whichever way round
    assert paired_recall(sv, sv, worse, 20)["difference"] == pytest.approx(
        neighbour_recall(sv, sv, 20) - neighbour_recall(sv, worse, 20)
    )


def test_neighbour_recall_breaks_ties_by_position():
    # all candidates equally far: the first k are the true ones, as a stable sort keeps them
    sv = np.zeros(40)
    assert neighbour_recall(sv, np.arange(40.0), 40) == 1.0
    assert neighbour_recall(sv, -np.arange(40.0), 40) == 0.0


def test_euclidean_distance():
    assert euclidean(np.zeros(2), np.array([3.0, 4.0])) == pytest.approx(5.0)
    q1 = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
    q2 = np.array([[1.0, 2.0, 2.0], [1.0, 1.0, 0.0]])
    np.testing.assert_allclose(euclidean(q1, q2), [3.0, 1.0])
    assert euclidean([1.0, 2.0], [1.0, 2.0]) == 0.0


def test_neighbour_recall_ties_at_the_cut_go_to_the_lower_positions():
    """Six candidates tie for places 9 to 14 of a 200-candidate group: recall counts the two
    of them first in the group, whatever numpy's default (unstable) sort would pick."""
    rng = np.random.default_rng(0)
    score = rng.permutation(np.concatenate([np.zeros(8), np.ones(6), 2 + np.arange(186.0)]))
    order = sorted(range(200), key=lambda i: (score[i], i))  # ties by position, by hand
    sv = np.empty(200)
    sv[order] = np.arange(200.0)  # the true nearest: that order exactly
    assert neighbour_recall(sv, score, 200) == 1.0
    assert neighbour_recall(score, sv, 200) == 1.0  # ties among the true distances alike
    # with the true nearest the 10 lowest-positioned of all 14 tied-or-better candidates
    # but the last two zero-score ones, exactly 8 of the 10 agree
    best = [i for i in order[:14] if score[i] == 0] + [i for i in order[:14] if score[i] == 1]
    truth = np.empty(200)
    truth[best[:8] + best[-2:]] = np.arange(10.0)
    truth[[i for i in range(200) if i not in best[:8] + best[-2:]]] = 10 + np.arange(190.0)
    assert neighbour_recall(truth, score, 200) == pytest.approx(0.8)
