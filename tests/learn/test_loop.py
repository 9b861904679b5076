"""The training loop both kinds of network share: a seed's draws stay what they were.

The loss histories below were recorded with the two loops as they were before the pairwise
network and the embedding shared one (``learn.loop.fit``): the split, the initialisation,
the batch order and the ranking term's groups come from the same draws, so a fixed seed
gives the same run. Training runs in torch alone (no C kernel), so the values do not depend
on the kernels' build; the tolerance leaves room for another BLAS's last bits.
"""

import numpy as np
import pytest

from sv_planning.learn import EmbedConfig, TrainConfig, train, train_embed
from sv_planning.learn.dataset import sample_pairs
from sv_planning.learn.ranking import RankingSet

PAIR = [  # (train_loss, lr, rank_loss, val_loss, val_mre) per epoch
    (1.0473430766, 0.00075, 0.021097554515, 0.920037865639, 0.686775803566),
    (1.025228022205, 0.00025, 0.020820022561, 0.911951422691, 0.685569643974),
    (1.016566297743, 0.0, 0.020713820433, 0.910533547401, 0.685498118401),
]
EMBED = [  # (train_loss, lr, rank_loss, val_mre) per epoch
    (0.577018755988, 0.0015, 0.031748733173, 1.059230208397),
    (0.512949173074, 0.0005, 0.024830355309, 0.991648972034),
    (0.48884421587, 0.0, 0.022241604825, 0.978457093239),
]


@pytest.fixture
def data(lshape):
    rng = np.random.default_rng(5)
    q1, q2, _ = sample_pairs(lshape, 400, rng, local_fraction=0.5)
    w = 1.0 / (lshape.upper - lshape.lower)
    sv = 0.02 + 0.1 * np.sqrt((((q2 - q1) * w) ** 2).sum(1))
    g1, g2, _ = sample_pairs(lshape, 100, rng, local_fraction=1.0, group_size=20)
    gsv = 0.02 + 0.1 * np.sqrt((((g2 - g1) * w) ** 2).sum(1))
    return q1, q2, sv, RankingSet(g1, g2, gsv, 20)


def _check(history, want, keys):
    assert [h["epoch"] for h in history] == [1, 2, 3]
    for h, row in zip(history, want):
        assert list(h) == ["epoch", *keys]
        assert [h[k] for k in keys] == pytest.approx(row, rel=1e-4, abs=1e-9)


def test_a_seeded_pairwise_run_is_the_one_recorded(lshape, data):
    q1, q2, sv, ranking = data
    cfg = TrainConfig(hidden=(16, 16), epochs=3, batch_size=64, rank_weight=0.5)
    res = train(q1, q2, sv, lshape.lower, lshape.upper, cfg, device="cpu", progress=False,
                periodic=lshape.revolute_coordinates, invariant=lshape.shift_invariant,
                ranking=ranking)  # fmt: skip
    assert (res.best_epoch, res.train_rows, res.val_rows) == (3, 360, 40)
    _check(res.history, PAIR, ["train_loss", "lr", "rank_loss", "val_loss", "val_mre"])


def test_a_seeded_embedding_run_is_the_one_recorded(lshape, data):
    q1, q2, sv, ranking = data
    cfg = EmbedConfig(hidden=(16, 16), dim=4, quad=2, fourier=2, coupling=2, frame=1, epochs=3,
                      batch_size=64, rank_weight=0.5)  # fmt: skip
    res = train_embed(q1, q2, sv, lshape.lower, lshape.upper, cfg, device="cpu", progress=False,
                      periodic=lshape.revolute_coordinates, invariant=lshape.shift_invariant,
                      ranking=ranking)  # fmt: skip
    assert (res.best_epoch, res.train_rows, res.val_rows) == (3, 380, 20)
    _check(res.history, EMBED, ["train_loss", "lr", "rank_loss", "val_mre"])
