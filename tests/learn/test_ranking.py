"""The ranking term of training: groups of short motions that share their start."""

from dataclasses import replace

import numpy as np
import pytest
import torch

from sv_planning.errors import SVPlanningError
from sv_planning.learn.dataset import sample_pairs
from sv_planning.learn.train import RankingSet, TrainConfig, train

WEIGHTS = np.linspace(1.0, 0.2, 7)


def _label(q1, q2):
    """A synthetic SV: a large term of the start alone, which squared error spends itself on,
    and a small one of the motion, which alone orders the candidates of one start."""
    start = 0.8 * np.sin(2 * q1[:, 0]) + 0.8 * np.cos(3 * q1[:, 1])
    return 0.01 * np.exp(start + np.abs(q2 - q1) @ WEIGHTS)


def _recall_at_3(net, q1, q2, sv, size):
    with torch.no_grad():
        pred = net(torch.tensor(q1, dtype=torch.float32), torch.tensor(q2, dtype=torch.float32))
    pred, sv = pred.numpy().reshape(-1, size), sv.reshape(-1, size)
    return np.mean(
        [len(set(np.argsort(a)[:3]) & set(np.argsort(b)[:3])) / 3 for a, b in zip(sv, pred)]
    )


def test_ranking_term_orders_the_candidates_of_a_start_better(panda):
    rng = np.random.default_rng(0)
    q1, q2, _ = sample_pairs(panda, 2000, rng, local_fraction=0.3)
    g1, g2, _ = sample_pairs(panda, 1200, rng, local_fraction=1.0, group_size=20)
    h1, h2, _ = sample_pairs(panda, 800, rng, local_fraction=1.0, group_size=20)
    ranking = RankingSet(g1, g2, _label(g1, g2), 20)
    gains = []
    for seed in (0, 1, 3):
        recall = []
        for weight in (0.0, 3.0):
            cfg = TrainConfig(hidden=(16, 16), epochs=20, batch_size=64, lr=3e-3, patience=None,
                              rank_weight=weight, rank_top=5, rank_groups=4, seed=seed)  # fmt: skip
            res = train(q1, q2, _label(q1, q2), panda.lower, panda.upper, cfg, progress=False,
                        ranking=ranking)  # fmt: skip
            recall.append(_recall_at_3(res.net, h1, h2, _label(h1, h2), 20))
            if weight:
                assert all(r["rank_loss"] >= 0 for r in res.history)
            else:
                assert "rank_loss" not in res.history[0]
        gains.append(recall[1] - recall[0])
    assert np.mean(gains) > 0.05  # measured: +0.12 on average, each seed better


def test_ranking_set_is_checked(panda):
    rng = np.random.default_rng(1)
    q1, q2, _ = sample_pairs(panda, 40, rng, local_fraction=1.0, group_size=10)
    sv = _label(q1, q2)
    cfg = TrainConfig(hidden=(8,), epochs=1, batch_size=16, patience=None, rank_weight=1.0)
    fit = lambda ranking, config=cfg: train(  # noqa: E731
        q1, q2, sv, panda.lower, panda.upper, config, progress=False, ranking=ranking
    )
    with pytest.raises(SVPlanningError, match="needs a ranking set"):
        fit(None)
    with pytest.raises(SVPlanningError, match="share their start"):
        fit(RankingSet(np.roll(q1, 1, axis=0), q2, sv, 10))
    with pytest.raises(SVPlanningError, match="whole groups of 7"):
        fit(RankingSet(q1, q2, sv, 7))
    with pytest.raises(SVPlanningError, match="do not match 7 degrees"):
        fit(RankingSet(q1[:, :6], q2[:, :6], sv, 10))
    with pytest.raises(SVPlanningError, match="positive"):
        fit(RankingSet(q1, q2, -sv, 10))
    with pytest.raises(SVPlanningError, match="log target"):
        fit(RankingSet(q1, q2, sv, 10), replace(cfg, target="linear"))
    with pytest.raises(SVPlanningError, match="rank_top must be >= 1"):
        fit(RankingSet(q1, q2, sv, 10), replace(cfg, rank_top=0))
    with pytest.raises(SVPlanningError, match="rank_weight must be >= 0"):
        fit(RankingSet(q1, q2, sv, 10), replace(cfg, rank_weight=float("nan")))
    assert fit(RankingSet(q1, q2, sv, 10)).history[0]["rank_loss"] >= 0
