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


def neighbour_recall(sv: np.ndarray, score: np.ndarray, group_size: int, k: int = 10) -> float:
    """Mean share of each query's k truly nearest candidates found among its k best-scored.

    Rows come in groups of ``group_size`` (one query, its candidates); ``sv`` is the true
    swept volume of each (query, candidate) motion and ``score`` any distance to rank by.
    """
    sv = np.asarray(sv).reshape(-1, group_size)
    score = np.asarray(score).reshape(-1, group_size)
    true_k = np.argsort(sv, axis=1, kind="stable")[:, :k]
    pred_k = np.argsort(score, axis=1, kind="stable")[:, :k]
    hits = [len(np.intersect1d(t, p)) for t, p in zip(true_k, pred_k)]
    return float(np.mean(hits) / k)


def euclidean(q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """Euclidean C-space distance, the baseline metric."""
    return np.linalg.norm(np.asarray(q2) - np.asarray(q1), axis=-1)
