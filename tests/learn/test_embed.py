"""The swept-volume embedding: training, symmetry, checkpoints, the shipped models."""

import json

import numpy as np
import pytest
import torch

from sv_planning import SweptVolumeLabeler
from sv_planning.errors import SVPlanningError
from sv_planning.learn import (
    CheckpointError,
    EmbedArchitecture,
    EmbedConfig,
    EmbedModel,
    EmbedNet,
    SVModel,
    distil,
    load_checkpoint,
    load_pretrained,
    save_embed_checkpoint,
    train_embed,
)
from sv_planning.learn.dataset import sample_pairs
from sv_planning.learn.embed_model import sv_of
from sv_planning.learn.embed_train import fit_dataset
from sv_planning.learn.train import RankingSet


def _meta(robot):
    return {
        "name": robot.name,
        "dof": robot.dof,
        "lower": [float(x) for x in robot.lower],
        "upper": [float(x) for x in robot.upper],
        "joint_names": list(robot.joint_names),
    }


def _model(robot, seed=0, dim=6, quad=0, fourier=0, coupling=0, frame=0):
    torch.manual_seed(seed)
    arch = EmbedArchitecture(
        robot.dof, (16, 16), dim, robot.revolute_coordinates, robot.shift_invariant, quad, fourier,
        coupling, frame,
    )  # fmt: skip
    return EmbedModel(EmbedNet(arch, robot.lower, robot.upper, 0.05), {"robot": _meta(robot)})


def _synthetic(robot, n, rng):
    """Labels of a known SV-like function: a floor plus a weighted Euclidean length."""
    q1, q2, _ = sample_pairs(robot, n, rng, local_fraction=0.5)
    w = 1.0 / (robot.upper - robot.lower)
    return q1, q2, 0.02 + 0.1 * np.sqrt((((q2 - q1) * w) ** 2).sum(1))


def test_training_decreases_the_loss_and_fits_a_simple_volume(lshape, rng):
    q1, q2, sv = _synthetic(lshape, 4000, rng)
    cfg = EmbedConfig(hidden=(32, 32), dim=8, epochs=6, batch_size=256, lr=3e-3)
    res = train_embed(
        q1, q2, sv, lshape.lower, lshape.upper, cfg,
        periodic=lshape.revolute_coordinates, invariant=lshape.shift_invariant, progress=False,
    )  # fmt: skip
    losses = [h["train_loss"] for h in res.history]
    assert losses[-1] < 0.5 * losses[0]
    assert res.history[res.best_epoch - 1]["val_mre"] < 0.15
    assert res.train_rows + res.val_rows == 4000


def test_ranking_term_trains(lshape, rng):
    q1, q2, sv = _synthetic(lshape, 1000, rng)
    g1, g2, _ = sample_pairs(lshape, 400, rng, local_fraction=1.0, group_size=20)
    w = 1.0 / (lshape.upper - lshape.lower)
    gsv = 0.02 + 0.1 * np.sqrt((((g2 - g1) * w) ** 2).sum(1))
    cfg = EmbedConfig(hidden=(16,), dim=4, epochs=2, batch_size=256, rank_weight=1.0)
    res = train_embed(
        q1, q2, sv, lshape.lower, lshape.upper, cfg, ranking=RankingSet(g1, g2, gsv, 20),
        progress=False,
    )  # fmt: skip
    assert all("rank_loss" in h and np.isfinite(h["rank_loss"]) for h in res.history)
    with pytest.raises(SVPlanningError, match="ranking set"):
        train_embed(q1, q2, sv, lshape.lower, lshape.upper, cfg, progress=False)


@pytest.mark.parametrize(
    "field, value",
    [("rank_temperature", 0.0), ("rank_temperature", -1.0), ("rank_groups", 0),
     ("rank_top", 0), ("rank_tie", -0.1), ("rank_weight", -1.0)],
)  # fmt: skip
def test_ranking_options_are_checked_as_the_pairwise_recipe_checks_them(lshape, rng, field, value):
    """The embedding's recipe shares the pairwise one's checks (a temperature of 0 would
    reach a division by zero in the hinge)."""
    from dataclasses import replace

    from sv_planning.learn.train import TrainConfig, train

    q1, q2, sv = _synthetic(lshape, 200, rng)
    g1, g2, _ = sample_pairs(lshape, 40, rng, local_fraction=1.0, group_size=20)
    ranking = RankingSet(g1, g2, np.full(40, 0.05), 20)
    cfg = replace(EmbedConfig(hidden=(8,), dim=2, epochs=1, rank_weight=1.0), **{field: value})
    with pytest.raises(SVPlanningError, match=rf"{field}.*got .*{value}"):
        train_embed(q1, q2, sv, lshape.lower, lshape.upper, cfg, ranking=ranking, progress=False)
    pair = replace(TrainConfig(hidden=(8,), epochs=1, rank_weight=1.0), **{field: value})
    with pytest.raises(SVPlanningError, match=rf"{field}.*got .*{value}"):
        train(q1, q2, sv, lshape.lower, lshape.upper, pair, ranking=ranking, progress=False)


def test_both_kinds_train_through_one_loop_and_return_one_result_type(lshape, rng):
    from sv_planning.learn.loop import TrainResult
    from sv_planning.learn.train import TrainConfig, train

    q1, q2, sv = _synthetic(lshape, 300, rng)
    embed = train_embed(q1, q2, sv, lshape.lower, lshape.upper,
                        EmbedConfig(hidden=(8,), dim=2, epochs=2, batch_size=64), progress=False)
    pair = train(q1, q2, sv, lshape.lower, lshape.upper,
                 TrainConfig(hidden=(8,), epochs=2, batch_size=64), progress=False)  # fmt: skip
    assert type(embed) is type(pair) is TrainResult
    assert [list(h) for h in embed.history] == [["epoch", "train_loss", "lr", "val_mre"]] * 2
    assert [list(h) for h in pair.history] == [["epoch", "train_loss", "lr", "val_loss",
                                                "val_mre"]] * 2  # fmt: skip
    assert embed.train_rows + embed.val_rows == pair.train_rows + pair.val_rows == 300


def test_bad_training_input_is_refused(lshape, rng):
    q1, q2, sv = _synthetic(lshape, 100, rng)
    with pytest.raises(SVPlanningError, match="positive"):
        train_embed(q1, q2, -sv, lshape.lower, lshape.upper, progress=False)
    with pytest.raises(SVPlanningError, match="do not match"):
        train_embed(q1, q2[:50], sv, lshape.lower, lshape.upper, progress=False)
    with pytest.raises(SVPlanningError, match="architecture"):
        EmbedArchitecture(6, (), 8)


@pytest.mark.parametrize("quad", [0, 3])
def test_prediction_is_symmetric_with_nonnegative_state_terms(any_robot, rng, quad):
    m = _model(any_robot, quad=quad)
    q1 = any_robot.sample_uniform(200, rng)
    q2 = any_robot.sample_uniform(200, rng)
    assert m.predict(q1, q2) == pytest.approx(m.predict(q2, q1), rel=1e-6)
    E, a = m.embed(q1)
    assert E.shape == (200, 6 + quad) and a.shape == (200,) and (a >= 0).all()
    diff = E[:, None].astype(float) - E[None, :5]
    d = np.linalg.norm(diff[..., :6], axis=2)
    want = a[:, None] + a[None, :5] + d + (diff[..., 6:] ** 2).sum(2)
    assert m.predict(q1[:5], q1[:5]) == pytest.approx(2 * a[:5], rel=1e-5)
    assert m.predict(q1, q1[0]) == pytest.approx(want[:, 0], rel=1e-5)
    # the numpy serving path is the torch network
    t = m.predict_torch(
        torch.as_tensor(q1, dtype=torch.float32), torch.as_tensor(q2, dtype=torch.float32)
    )
    assert m.predict(q1, q2) == pytest.approx(t.numpy(), rel=1e-4)


@pytest.mark.parametrize("quad, fourier", [(0, 0), (3, 0), (0, 4), (3, 4)])
def test_free_body_embedding_is_shift_invariant(lshape, rng, quad, fourier):
    m = _model(lshape, quad=quad, fourier=fourier)
    q1 = lshape.sample_uniform(50, rng)
    q2 = lshape.sample_uniform(50, rng)
    shift = np.zeros(6)
    shift[:3] = [0.3, -0.2, 0.1]
    assert m.predict(q1 + shift, q2 + shift) == pytest.approx(m.predict(q1, q2), rel=1e-4)


def test_waves_join_the_metric_and_follow_the_position(lshape, rng):
    m = _model(lshape, quad=3, fourier=4)
    assert m.dim == 6 + 8 and "fourier=4" in repr(m)
    q1, q2 = lshape.sample_uniform(100, rng), lshape.sample_uniform(100, rng)
    E1, a1 = m.embed(q1)
    E2, a2 = m.embed(q2)
    assert E1.shape == (100, 6 + 8 + 3)
    diff = E1.astype(float) - E2
    want = a1 + a2 + np.linalg.norm(diff[:, :14], axis=1) + (diff[:, 14:] ** 2).sum(1)
    assert m.predict(q1, q2) == pytest.approx(want, rel=1e-5)
    t = m.predict_torch(
        torch.as_tensor(q1, dtype=torch.float32), torch.as_tensor(q2, dtype=torch.float32)
    )
    assert m.predict(q1, q2) == pytest.approx(t.numpy(), rel=1e-4)
    # a wave's pair keeps its length and turns by ω · Δp when the body moves
    shift = np.zeros(6)
    shift[:3] = [0.2, 0.1, -0.3]
    moved, _ = m.embed(q1 + shift)
    w, wm = E1[:, 6:14].reshape(100, 4, 2), moved[:, 6:14].reshape(100, 4, 2)
    assert np.linalg.norm(wm, axis=2) == pytest.approx(np.linalg.norm(w, axis=2), rel=1e-4)
    angle = np.arctan2(wm[..., 1], wm[..., 0]) - np.arctan2(w[..., 1], w[..., 0])
    turn = m.net.omega.detach().numpy() @ shift[:3]
    assert np.allclose(np.angle(np.exp(1j * (angle - turn))), 0, atol=1e-3)
    assert not np.allclose(angle, 0, atol=1e-2)
    with pytest.raises(SVPlanningError, match="shift-invariant"):
        EmbedArchitecture(7, (8,), 4, fourier=2)


@pytest.mark.parametrize("name, coupling, frame", [("panda", 3, 0), ("lshape", 2, 3)])
def test_coupling_terms_join_the_metric(name, coupling, frame, request, rng, tmp_path):
    """SV′ with G (and H for a free body) is the torch network's, symmetric, 2a for no motion,
    never below the uncoupled terms (which the kd-tree bounds), shift invariant for a free
    body, and survives a checkpoint."""
    robot = request.getfixturevalue(name)
    m = _model(robot, quad=3, fourier=2 if frame else 0, coupling=coupling, frame=frame)
    assert f"coupling={coupling}" in repr(m) and m.coupled.rows == coupling
    q1, q2 = robot.sample_uniform(300, rng), robot.sample_uniform(300, rng)
    got = m.predict(q1, q2)
    t = m.predict_torch(
        torch.as_tensor(q1, dtype=torch.float32), torch.as_tensor(q2, dtype=torch.float32)
    )
    assert got == pytest.approx(t.numpy(), rel=1e-4)
    assert got == pytest.approx(m.predict(q2, q1), rel=1e-6)
    E1, a1 = m.embed(q1)
    E2, a2 = m.embed(q2)
    width = m.dim + 3
    # G, H and the zeros that make the network's outputs whole vectors for the C loop
    cp = m.coupled
    assert cp.width - cp.pad == coupling * robot.dof + frame * 3 and m.packed.mlp.dims[-1] % 16 == 0
    assert E1.shape == (300, width + cp.width) and not E1[:, width + cp.width - cp.pad :].any()
    plain = sv_of(E1[:, :width].astype(float) - E2[:, :width], a1.astype(float) + a2, m.dim)
    assert (got >= plain * (1 - 1e-6)).all() and (got > plain * (1 + 1e-4)).mean() > 0.5
    assert m.predict(q1[:5], q1[:5]) == pytest.approx(2 * a1[:5], rel=1e-5)
    if frame:
        shift = np.zeros(6)
        shift[:3] = [0.3, -0.2, 0.1]
        assert m.predict(q1 + shift, q2 + shift) == pytest.approx(got, rel=1e-4)
    path = save_embed_checkpoint(tmp_path / "c", m.net, _meta(robot), {})
    back = EmbedModel.load(path, robot)
    assert back.net.arch == m.net.arch and back.predict(q1, q2) == pytest.approx(got, rel=1e-7)
    with pytest.raises(SVPlanningError, match="coupling"):
        EmbedArchitecture(7, (8,), 4, coupling=-1)
    with pytest.raises(SVPlanningError, match="shift-invariant"):
        EmbedArchitecture(7, (8,), 4, frame=2)


def test_predict_checks_shapes(lshape):
    m = _model(lshape)
    with pytest.raises(SVPlanningError, match="shape"):
        m.predict(np.zeros(5), np.zeros(6))
    with pytest.raises(SVPlanningError, match="rows"):
        m.predict(np.zeros((3, 6)), np.zeros((2, 6)))
    with pytest.raises(SVPlanningError, match="NaN"):
        m.embed(np.full(6, np.nan))


def test_checkpoint_round_trip_and_refusals(tmp_path, lshape, panda, rng):
    m = _model(lshape)
    path = save_embed_checkpoint(
        tmp_path / "e", m.net, _meta(lshape), {"resolution": 0.025, "steps": 100},
        training={"recipe": "embed"},
    )  # fmt: skip
    meta = json.loads((path / "checkpoint.json").read_text())
    assert meta["kind"] == "embed" and meta["recipe"] == "embed"
    back = EmbedModel.load(path, lshape)
    q1, q2 = lshape.sample_uniform(20, rng), lshape.sample_uniform(20, rng)
    assert back.predict(q1, q2) == pytest.approx(m.predict(q1, q2), rel=1e-7)
    assert isinstance(load_checkpoint(path), EmbedModel)
    with pytest.raises(CheckpointError, match="lshape"):
        EmbedModel.load(path, panda)
    with pytest.raises(CheckpointError, match="format"):
        SVModel.load(path)  # not a pairwise checkpoint
    with pytest.raises(CheckpointError, match="format"):
        EmbedModel.load(load_pretrained("lshape", "fast").path)
    (path / "model.safetensors").write_bytes(b"\x00garbage" * 10)
    with pytest.raises(CheckpointError, match="safetensors"):
        EmbedModel.load(path)
    (path / "checkpoint.json").write_text("{not json")
    with pytest.raises(CheckpointError, match="JSON"):
        EmbedModel.load(path)


def test_embedding_check_robot_takes_allow_changed_robot(tmp_path, lshape):
    record = {**_meta(lshape), "spec": lshape.spec.to_dict(), "sha256": "1" * 64}
    path = save_embed_checkpoint(tmp_path / "e", _model(lshape).net, record, {"steps": 100})
    model = EmbedModel.load(path)
    with pytest.raises(CheckpointError, match="changed since training"):
        model.check_robot(lshape)
    with pytest.warns(UserWarning, match="used anyway"):
        model.check_robot(lshape, allow_changed_robot=True)
    with pytest.raises(CheckpointError, match="changed since training"):
        load_checkpoint(path, lshape)
    with pytest.warns(UserWarning, match="used anyway"):
        loaded = load_checkpoint(path, lshape, allow_changed_robot=True)
    assert isinstance(loaded, EmbedModel) and loaded.allow_changed_robot is True
    with pytest.warns(UserWarning, match="used anyway"):
        loaded.check_robot(lshape)  # the model's own permission, from the load


@pytest.mark.parametrize("variant", ["embed", "fast"])
def test_a_served_model_pickles_and_comes_back_the_same(variant, rng):
    import pickle

    model = load_pretrained("lshape", variant)
    model.allow_changed_robot = True
    back = pickle.loads(pickle.dumps(model))
    q1, q2 = model.lower + rng.random((20, 6)) * (model.upper - model.lower), model.upper
    assert type(back) is type(model) and back.allow_changed_robot is True
    np.testing.assert_array_equal(back.predict(q1, q2), model.predict(q1, q2))


def test_packed_embedding_refuses_malformed_buffers(lshape, rng):
    """embed_query's model object checks every size and index it reads, once, when built:
    wrong buffers raise ValueError instead of reading past them."""
    from sv_planning.learn import packing

    m = _model(lshape, quad=3, fourier=2, coupling=2, frame=1)
    p = m.packed
    good = dict(
        dims=p.mlp.dims, first=p.mlp.first_w, hidden=p.mlp.half_w, biases=p.mlp.flat_b,
        trig=np.asarray(m.net.arch.trig, np.int32), skip=p.skip, scale=float(m.scale),
        metric_dim=m.dim, omega=p.omega, invariant=p.invariant.astype(np.int32),
        wave0=p.wave0, coupling=m.coupling, frame=m.frame,
        frame_coordinates=np.asarray(m.coupled.frame_coordinates, np.int32), pad=p.pad,
    )  # fmt: skip
    kernel = packing.native.PackedEmbedding(**good)
    assert (kernel.dof, kernel.width, kernel.coupled_width) == (6, m.dim + 3, m.coupled.matrices)
    i32 = lambda *v: np.array(v, np.int32)  # noqa: E731
    bad = {
        "dims": [i32(5), good["dims"][:-1], good["dims"].astype(np.int64),
                 np.where(np.arange(len(good["dims"])) == 1, 0, good["dims"]).astype(np.int32)],
        "first": [good["first"][:-1]],
        "hidden": [good["hidden"][:-1], np.zeros(0, good["hidden"].dtype)],
        "biases": [good["biases"][1:]],
        "trig": [i32(0, 1, 2, 3, 4, 5, 6), i32(*[99] * len(good["trig"])), b"\x01"],
        "skip": [good["skip"][:-1], good["skip"][:, :-1].copy()],
        "metric_dim": [0, m.dim + 4, 10**6],
        "omega": [np.zeros((10, 3), np.float32), good["omega"].ravel()[:-1].copy()],
        "invariant": [i32(6, 7), i32(-1, 0), i32(0)],
        "wave0": [-1, m.dim],
        "coupling": [-1, 50],
        "frame": [-1, 0, 99],
        "frame_coordinates": [i32(), i32(6), i32(0, 1)],
        "pad": [-1, 10**6],
    }  # fmt: skip
    for field, values in bad.items():
        for value in values:
            with pytest.raises(ValueError, match="PackedEmbedding"):
                packing.native.PackedEmbedding(**{**good, field: value})
    with pytest.raises(TypeError):
        packing.native.PackedEmbedding(**{**good, "scale": "big"})
    with pytest.raises(TypeError, match="already built"):
        kernel.__init__(**good)  # its buffers stay those it was checked with
    # a query's own buffers are checked on every call, against the model's sizes
    cache_rows, stride = 8, m.dim + 3 + 4
    F = np.zeros((1, stride, 8), np.float32)
    A = np.zeros(cache_rows, np.float32)
    blocks = (np.zeros((1, 6, 8), np.float32), np.zeros((1, m.coupled.matrices, 8),
                                                         m.coupled.dtype))  # fmt: skip
    origin = np.zeros(m.dim + 3, np.float32)
    q, new = lshape.sample_uniform(1, rng)[0], lshape.sample_uniform(2, rng)
    out = np.empty(2)
    m.query_cache(q, new, F, A, 0, origin, out, False, blocks)
    assert out == pytest.approx(m.predict(q, new), rel=1e-4)
    for args in [(q[:-1], new, F, A, 0, origin, np.empty(2)),
                 (q, new[:, :-1].copy(), F, A, 0, origin, np.empty(2)),
                 (q, new, F[:, :-1].copy(), A, 0, origin, np.empty(2)),
                 (q, new, F, A, 7, origin, np.empty(9)),
                 (q, new, F, A, -1, origin, np.empty(1)),
                 (q, new, F, A, 0, origin[:-1].copy(), np.empty(2)),
                 (q, new, F, A, 0, origin, np.empty(3))]:  # fmt: skip
        with pytest.raises(ValueError, match="embed_query"):
            m.query_cache(*args, False, blocks)
    with pytest.raises(ValueError, match="embed_query"):
        m.query_cache(q, new, F, A, 0, origin, out, False, None)  # coupling rows missing
    with pytest.raises(TypeError):
        packing.native.embed_query(object(), q, new, F, A, 0, origin, out, False, *blocks)


def test_quadratic_checkpoint_round_trip_and_one_without_the_field(tmp_path, lshape, rng):
    m = _model(lshape, quad=4)
    path = save_embed_checkpoint(tmp_path / "q", m.net, _meta(lshape), {})
    meta = json.loads((path / "checkpoint.json").read_text())
    assert meta["architecture"]["quad"] == 4
    back = EmbedModel.load(path, lshape)
    q1, q2 = lshape.sample_uniform(20, rng), lshape.sample_uniform(20, rng)
    assert back.quad == 4 and back.predict(q1, q2) == pytest.approx(m.predict(q1, q2), rel=1e-7)
    # a checkpoint written before the field existed is the metric-only form
    plain = save_embed_checkpoint(tmp_path / "p", _model(lshape).net, _meta(lshape), {})
    meta = json.loads((plain / "checkpoint.json").read_text())
    for field in ("quad", "fourier", "coupling", "frame"):
        del meta["architecture"][field]
    (plain / "checkpoint.json").write_text(json.dumps(meta))
    old = EmbedModel.load(plain)
    assert old.quad == 0 and old.net.arch.fourier == 0 and not old.coupled
    for bad in (-1, 1.5, True):
        with pytest.raises(SVPlanningError, match="quad"):
            EmbedArchitecture(6, (8,), 4, quad=bad)
        with pytest.raises(SVPlanningError, match="fourier"):
            EmbedArchitecture(6, (8,), 4, invariant=(0,), fourier=bad)


def test_wave_checkpoint_round_trip(tmp_path, lshape, rng):
    m = _model(lshape, quad=2, fourier=3)
    path = save_embed_checkpoint(tmp_path / "w", m.net, _meta(lshape), {})
    back = EmbedModel.load(path, lshape)
    assert back.net.arch.fourier == 3
    assert torch.equal(back.net.omega, m.net.omega)
    q1, q2 = lshape.sample_uniform(20, rng), lshape.sample_uniform(20, rng)
    assert back.predict(q1, q2) == pytest.approx(m.predict(q1, q2), rel=1e-7)


def test_checkpoint_with_wrong_weights_is_refused(tmp_path, lshape):
    a = save_embed_checkpoint(tmp_path / "a", _model(lshape, dim=6).net, _meta(lshape), {})
    b = save_embed_checkpoint(tmp_path / "b", _model(lshape, dim=4).net, _meta(lshape), {})
    (a / "model.safetensors").write_bytes((b / "model.safetensors").read_bytes())
    with pytest.raises(CheckpointError, match="does not fit"):
        EmbedModel.load(a)


def test_distil_labels_with_the_teacher(panda, rng):
    teacher = load_pretrained("panda", "fast")
    q1, q2, sv = distil(teacher, 300, rng, local_fraction=0.5, group_size=3)
    assert q1.shape == q2.shape == (300, 7) and (q1[::3] == q1[1::3]).all()
    assert sv == pytest.approx(teacher.predict(q1, q2))
    assert ((q1 >= panda.lower) & (q2 <= panda.upper)).all()
    with pytest.raises(SVPlanningError, match="multiple"):
        distil(teacher, 10, rng, group_size=3)


def test_fit_on_distilled_rows_records_the_teacher():
    cfg = EmbedConfig(hidden=(16,), dim=4, epochs=1, batch_size=256)
    res, record = fit_dataset(None, cfg, distil_rows=600, robot="iiwa14", teacher="fast",
                              progress=False)  # fmt: skip
    assert record["distilled"]["teacher"] == "models/iiwa14/fast"
    assert res.train_rows + res.val_rows == 600
    with pytest.raises(SVPlanningError, match="distil_rows"):
        fit_dataset(None, cfg, robot="iiwa14", progress=False)


@pytest.mark.parametrize("name", ["lshape", "panda", "iiwa14"])
def test_shipped_embeddings_meet_a_floor_on_fresh_labels(name, request):
    """A handful of motions labeled now: the shipped embedding must be near the labels
    and rank them better than Euclidean distance (a check that a wrong model fails)."""
    robot = request.getfixturevalue(name)
    model = load_pretrained(robot, "embed")
    assert isinstance(model, EmbedModel) and model.robot_name == name
    rng = np.random.default_rng(2024)
    q1, q2, _ = sample_pairs(robot, 40, rng, local_fraction=0.5)
    sv = SweptVolumeLabeler(robot).volumes(q1, q2)
    pred = model.predict(q1, q2)
    mre = float(np.mean(np.abs(pred - sv) / sv))
    assert mre < 0.2, mre
    from scipy.stats import spearmanr

    assert spearmanr(pred, sv).statistic > 0.8
