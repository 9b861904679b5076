"""`evaluate` reports the numbers a plain reimplementation computes from the same rows.

The model is a stand-in whose predictions are chosen, so every figure can be worked out
independently; the rows are made so that swapping prediction and label, or ranking the
recall by Euclidean distance instead of SV′, changes the figures.
"""

import numpy as np
import pytest
from scipy.stats import rankdata

from sv_planning.learn.dataset import Dataset
from sv_planning.learn.evaluate import evaluate


class Predicts:
    """Returns fixed predictions for the rows it is asked about, in order."""

    def __init__(self, pred):
        self.pred = np.asarray(pred, dtype=np.float64)

    def predict(self, q1, q2):
        assert len(q1) == len(self.pred)
        return self.pred


def _dataset(q1, q2, sv, group_size=1) -> Dataset:
    return Dataset(
        q1=np.asarray(q1, dtype=np.float64),
        q2=np.asarray(q2, dtype=np.float64),
        sv=np.asarray(sv, dtype=np.float64),
        local=np.zeros(len(sv), dtype=bool),
        manifest={"spec": {"group_size": group_size}},
    )


def _spearman(a, b) -> float:
    ra, rb = rankdata(a), rankdata(b)
    ra, rb = ra - ra.mean(), rb - rb.mean()
    return float((ra * rb).sum() / np.sqrt((ra**2).sum() * (rb**2).sum()))


def test_regression_figures_by_hand():
    rng = np.random.default_rng(3)
    q1, q2 = rng.uniform(-1, 1, (6, 2)), rng.uniform(-1, 1, (6, 2))
    sv = np.array([1.0, 2.0, 4.0, 8.0, 3.0, 5.0])
    pred = np.array([1.5, 1.0, 4.0, 10.0, 2.0, 5.5])
    out = evaluate(Predicts(pred), {"test": _dataset(q1, q2, sv)})["test"]
    err = [p - s for p, s in zip(pred, sv)]
    assert out["rows"] == 6
    assert out["mae"] == pytest.approx(sum(abs(e) for e in err) / 6)
    assert out["mre"] == pytest.approx(sum(abs(e) / s for e, s in zip(err, sv)) / 6)
    mean = sum(sv) / 6
    r2 = 1 - sum(e * e for e in err) / sum((s - mean) ** 2 for s in sv)
    assert out["r2"] == pytest.approx(r2)
    assert out["spearman"] == pytest.approx(_spearman(sv, pred))
    dist = np.sqrt(((q2 - q1) ** 2).sum(axis=1))
    assert out["spearman_euclidean"] == pytest.approx(_spearman(sv, dist))
    # the relative error is relative to the label, not to the prediction
    assert out["mre"] != pytest.approx(sum(abs(e) / p for e, p in zip(err, pred)) / 6)


def test_recall_is_of_the_prediction_and_euclidean_beside_it():
    """Two queries of 12 candidates: SV′ ranks one query's nearest right, Euclidean neither."""
    size, k = 12, 10
    q1 = np.zeros((2 * size, 2))
    q2 = np.zeros((2 * size, 2))
    sv = np.zeros(2 * size)
    pred = np.zeros(2 * size)
    for g in range(2):
        rows = slice(g * size, (g + 1) * size)
        sv[rows] = np.arange(1, size + 1)  # candidate j's true SV: j + 1
        # Euclidean distance ranks the candidates backwards
        q2[rows, 0] = np.arange(size, 0, -1)
        # the first query's prediction is right; the second's swaps candidates 0 and 11
        p = np.arange(1, size + 1, dtype=float)
        if g == 1:
            p[[0, size - 1]] = p[[size - 1, 0]]
        pred[rows] = p
    out = evaluate(Predicts(pred), {"groups": _dataset(q1, q2, sv, group_size=size)})["groups"]
    assert (out["queries"], out["candidates"]) == (2, size)

    def hits(score, truth):
        best = set(np.argsort(score, kind="stable")[:k])
        return len(best & set(np.argsort(truth, kind="stable")[:k]))

    want = sum(hits(pred[g * size : (g + 1) * size], sv[:size]) for g in range(2)) / (2 * k)
    assert want == pytest.approx((10 + 9) / 20)
    assert out["recall@10"] == pytest.approx(want)
    # backwards: of the 10 truly nearest (1..10), the 10 farthest by Euclidean keep 8
    assert out["recall@10_euclidean"] == pytest.approx(8 / 10)
