"""Accuracy of a swept-volume predictor: errors, correlation and neighbour ranking."""

from __future__ import annotations

import numpy as np
from scipy.stats import spearmanr


def regression_metrics(sv: np.ndarray, pred: np.ndarray) -> dict:
    """MAE (m³), mean relative error, R² and Spearman ρ of ``pred`` against ``sv``."""
    sv = np.asarray(sv, dtype=np.float64)
    pred = np.asarray(pred, dtype=np.float64)
    err = pred - sv
    ss_res = float((err**2).sum())
    ss_tot = float(((sv - sv.mean()) ** 2).sum())
    return {
        "rows": int(len(sv)),
        "mae": float(np.abs(err).mean()),
        "mre": float((np.abs(err) / sv).mean()),
        "r2": 1.0 - ss_res / ss_tot if ss_tot > 0 else float("nan"),
        "spearman": float(spearmanr(sv, pred).statistic),
    }


def neighbour_hits(sv: np.ndarray, score: np.ndarray, group_size: int, k: int = 10) -> np.ndarray:
    """Per query, how many of its k truly nearest candidates are among its k best-scored.

    Rows come in groups of ``group_size`` (one query, its candidates); ``sv`` is the true
    swept volume of each (query, candidate) motion and ``score`` any distance to rank by.
    Returns an integer array, one entry per group.
    """
    sv = np.asarray(sv).reshape(-1, group_size)
    score = np.asarray(score).reshape(-1, group_size)
    true_k = np.argsort(sv, axis=1, kind="stable")[:, :k]
    pred_k = np.argsort(score, axis=1, kind="stable")[:, :k]
    return np.array([len(np.intersect1d(t, p)) for t, p in zip(true_k, pred_k)], dtype=np.int64)


def neighbour_recall(sv: np.ndarray, score: np.ndarray, group_size: int, k: int = 10) -> float:
    """Mean share of each query's k truly nearest candidates found among its k best-scored.

    Rows come in groups of ``group_size`` (one query, its candidates); ``sv`` is the true
    swept volume of each (query, candidate) motion and ``score`` any distance to rank by.
    """
    return float(neighbour_hits(sv, score, group_size, k).mean() / k)


def paired_recall(
    sv: np.ndarray,
    score: np.ndarray,
    baseline: np.ndarray,
    group_size: int,
    k: int = 10,
    resamples: int = 10_000,
    seed: int = 0,
) -> dict:
    """Recall@k of ``score`` minus that of ``baseline`` on the same groups, with its spread.

    The queries are the unit: the difference of the two recalls is the mean over queries of
    the per-query difference, and its 95 % interval is the percentile bootstrap over queries
    (``resamples`` draws). Returns ``queries``, ``difference``, ``low``, ``high`` and
    ``se`` (the per-query differences' standard error).
    """
    d = (neighbour_hits(sv, score, group_size, k) - neighbour_hits(sv, baseline, group_size, k)) / k
    n = len(d)
    rng = np.random.default_rng(seed)
    means = d[rng.integers(0, n, size=(resamples, n))].mean(axis=1)
    low, high = np.percentile(means, [2.5, 97.5])
    return {
        "queries": int(n),
        "difference": float(d.mean()),
        "low": float(low),
        "high": float(high),
        "se": float(d.std(ddof=1) / np.sqrt(n)) if n > 1 else float("nan"),
    }


def euclidean(q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """Euclidean C-space distance, the baseline metric."""
    return np.linalg.norm(np.asarray(q2) - np.asarray(q1), axis=-1)
