import json

import numpy as np
import pytest
import torch

import sv_planning as sv
from sv_planning.learn import SVModel, load_pretrained, save_checkpoint, train
from sv_planning.learn.checkpoint import CheckpointError
from sv_planning.learn.metrics import neighbour_recall, regression_metrics
from sv_planning.learn.model import Architecture, Normalization, NumpyMLP, SVNet
from sv_planning.learn.train import DEFAULT, PAPER, TrainConfig


def _net(dof=6, **kw):
    arch = Architecture(dof=dof, hidden=(16, 8), **kw)
    lower, upper = -np.ones(dof), np.ones(dof) * 2
    return SVNet(arch, Normalization(lower, upper, -1.5, 0.5))


FEATURE_SETS = [
    {"features": "pair"},
    {"features": "midpoint"},
    {"features": "midpoint", "invariant": (0, 1, 2)},
    {"features": "trig", "periodic": (3, 4, 5)},
    {"features": "path", "periodic": (1, 3, 4, 5), "invariant": (0,)},
]


@pytest.mark.parametrize("kw", FEATURE_SETS)
@pytest.mark.parametrize("target", ["linear", "log"])
def test_symmetric_network_is_exactly_symmetric(kw, target):
    net = _net(target=target, symmetric=True, **kw)
    a, b = torch.rand(50, 6), torch.rand(50, 6)
    torch.testing.assert_close(net(a, b), net(b, a), rtol=0, atol=1e-7)


@pytest.mark.parametrize("kw", FEATURE_SETS)
@pytest.mark.parametrize("rows", [1, 3, 40, 300])  # the C path up to PAIRS_IN_C_LOOP, then BLAS
@pytest.mark.parametrize("symmetric", [True, False])
def test_numpy_forward_matches_torch(kw, rows, symmetric):
    net = _net(target="log", symmetric=symmetric, **kw)
    a, b = np.random.default_rng(0).uniform(-1, 2, (2, rows, 6))
    ours = NumpyMLP.from_net(net)(a, b)
    _round_hidden_weights(net)  # NumpyMLP serves them as float16
    ref = net(torch.tensor(a, dtype=torch.float32), torch.tensor(b, dtype=torch.float32))
    np.testing.assert_allclose(ours, ref.detach().numpy(), rtol=1e-5)


def _round_hidden_weights(net):
    linears = [m for m in net.mlp if isinstance(m, torch.nn.Linear)]
    with torch.no_grad():
        for m in linears[1:]:
            m.weight.copy_(m.weight.half().float())


@pytest.mark.parametrize("hidden", [(256, 128), (300, 150, 17)])  # register blocks and tails
@pytest.mark.parametrize("features", ["midpoint", "path"])
@pytest.mark.parametrize("rows", [1, 2, 5, 16, 40])
def test_wide_network_small_batches_match_torch(hidden, features, rows):
    arch = Architecture(
        dof=6,
        hidden=hidden,
        features=features,
        symmetric=True,
        target="log",
        periodic=(3, 4, 5) if features == "path" else (),
    )
    net = SVNet(arch, Normalization(-np.ones(6), 2 * np.ones(6), -1.5, 0.5))
    a, b = np.random.default_rng(rows).uniform(-1, 2, (2, rows, 6))
    ours = NumpyMLP.from_net(net)(a, b)
    _round_hidden_weights(net)
    ref = net(torch.tensor(a, dtype=torch.float32), torch.tensor(b, dtype=torch.float32))
    np.testing.assert_allclose(ours, ref.detach().numpy(), rtol=1e-5)


def test_float16_serving_moves_predictions_little():
    net = _net(target="log", symmetric=True, features="midpoint")
    a, b = np.random.default_rng(3).uniform(-1, 2, (2, 200, 6))
    served = NumpyMLP.from_net(net)(a, b)
    exact = net(torch.tensor(a, dtype=torch.float32), torch.tensor(b, dtype=torch.float32))
    np.testing.assert_allclose(served, exact.detach().numpy(), rtol=2e-3)


def test_path_features_are_path_averages():
    net = _net(features="path", periodic=(3, 4, 5))
    q1, q2 = torch.rand(4, 6) * 6 - 3, torch.rand(4, 6) * 6 - 3
    feats = net._features(q1, q2, q1, q2)[:, 18:]  # after m (6), d (6), |d| (6)
    combos = net.combos
    t = torch.linspace(0, 1, 20001)[:, None, None]
    path = (1 - t) * q1 + t * q2  # (T, 4, 6)
    u = path @ combos
    k = combos.shape[1]
    torch.testing.assert_close(feats[:, :k], torch.sin(u).mean(0), atol=2e-4, rtol=0)
    torch.testing.assert_close(feats[:, k:], torch.cos(u).mean(0), atol=2e-4, rtol=0)


def test_invariant_coordinates_ignore_a_common_shift():
    net = _net(features="midpoint", invariant=(0, 1, 2), symmetric=True)
    q1, q2 = torch.rand(5, 6), torch.rand(5, 6)
    shift = torch.tensor([0.3, -0.2, 0.1, 0, 0, 0])
    torch.testing.assert_close(net(q1, q2), net(q1 + shift, q2 + shift), atol=1e-6, rtol=0)


def test_target_encoding_round_trip():
    net = _net(target="log")
    sv_ = torch.tensor([0.01, 0.2, 0.7])
    torch.testing.assert_close(net.decode(net.encode_target(sv_)), sv_)


def _toy_data(robot, n, rng):
    lab = sv.SweptVolumeLabeler(robot, resolution=0.05, steps=10)
    q1, q2 = robot.sample_uniform(n, rng), robot.sample_uniform(n, rng)
    return q1, q2, lab.volumes(q1, q2)


def test_training_learns_and_checkpoint_round_trips(tmp_path, lshape, rng):
    q1, q2, y = _toy_data(lshape, 600, rng)
    cfg = TrainConfig(hidden=(32, 32), epochs=30, batch_size=64, lr=3e-3, patience=None)
    res = train(q1[:500], q2[:500], y[:500], lshape.lower, lshape.upper, cfg, progress=False)
    first, last = res.history[0]["val_mre"], res.history[-1]["val_mre"]
    assert last < 0.7 * first
    robot = {
        "name": "lshape",
        "dof": 6,
        "lower": lshape.lower.tolist(),
        "upper": lshape.upper.tolist(),
        "joint_names": list(lshape.joint_names),
    }
    save_checkpoint(tmp_path / "ck", res.net, robot, {"resolution": 0.05, "steps": 10})
    model = SVModel.load(tmp_path / "ck", robot=lshape)
    pred = model.predict(q1[500:], q2[500:])
    _round_hidden_weights(res.net)  # as served
    with torch.no_grad():
        ref = res.net(
            torch.tensor(q1[500:], dtype=torch.float32), torch.tensor(q2[500:], dtype=torch.float32)
        ).numpy()
    np.testing.assert_allclose(pred, ref, rtol=1e-5)
    assert regression_metrics(y[500:], pred)["mre"] < 0.5
    # one query against many candidates broadcasts
    np.testing.assert_allclose(
        model.predict(q1[500], q2[500:510]), model.predict(np.tile(q1[500], (10, 1)), q2[500:510])
    )


def test_paper_recipe_is_the_papers():
    assert PAPER.hidden == (1024, 512, 256) and PAPER.lr == 0.1 and PAPER.batch_size == 100
    assert PAPER.epochs == 500 and PAPER.optimizer == "sgd" and PAPER.features == "pair"
    assert not PAPER.standardize and PAPER.target == "linear"
    assert DEFAULT.val_fraction > 0 and DEFAULT.patience


@pytest.fixture
def checkpoint(tmp_path, lshape):
    net = _net()
    robot = {
        "name": "lshape",
        "dof": 6,
        "lower": [-1.0] * 6,
        "upper": [2.0] * 6,
        "joint_names": list(lshape.joint_names),
    }
    return save_checkpoint(tmp_path / "ck", net, robot, {"resolution": 0.05, "steps": 10})


def test_checkpoint_for_another_robot(checkpoint, panda, lshape):
    with pytest.raises(CheckpointError, match="made for 'lshape' .6 DOF., not for 'panda' .7 DOF."):
        SVModel.load(checkpoint, robot=panda)
    with pytest.raises(CheckpointError, match="other bounds"):
        SVModel.load(checkpoint, robot=lshape)


def test_corrupt_and_missing_checkpoints(checkpoint, tmp_path):
    with pytest.raises(CheckpointError, match="not found"):
        SVModel.load(tmp_path / "nowhere")
    w = checkpoint / "model.safetensors"
    w.write_bytes(w.read_bytes()[:100])
    with pytest.raises(CheckpointError, match="not a readable safetensors"):
        SVModel.load(checkpoint)
    (checkpoint / "checkpoint.json").write_text("{")
    with pytest.raises(CheckpointError, match="not valid JSON"):
        SVModel.load(checkpoint)


def test_weights_for_another_architecture(checkpoint):
    meta = json.loads((checkpoint / "checkpoint.json").read_text())
    meta["architecture"]["hidden"] = [16, 9]
    (checkpoint / "checkpoint.json").write_text(json.dumps(meta))
    with pytest.raises(CheckpointError, match="does not fit the architecture"):
        SVModel.load(checkpoint)


def test_pickle_is_never_loaded(checkpoint):
    # a torch.save pickle dressed as safetensors must be refused, not executed
    torch.save({"x": torch.zeros(1)}, checkpoint / "model.safetensors")
    with pytest.raises(CheckpointError):
        SVModel.load(checkpoint)


def test_predict_bad_input(checkpoint):
    model = SVModel.load(checkpoint)
    with pytest.raises(sv.SVPlanningError, match=r"shape \(6,\)"):
        model.predict(np.zeros(5), np.zeros(6))
    with pytest.raises(sv.SVPlanningError, match="NaN"):
        model.predict(np.full(6, np.nan), np.zeros(6))
    with pytest.raises(sv.SVPlanningError, match="3 rows and q2 2"):
        model.predict(np.zeros((3, 6)), np.zeros((2, 6)))


def test_unknown_pretrained():
    with pytest.raises(CheckpointError, match="no pretrained 'huge' model for 'lshape'"):
        load_pretrained("lshape", variant="huge")


def test_neighbour_recall():
    sv_ = np.arange(40.0)
    assert neighbour_recall(sv_, sv_, 20) == 1.0
    assert neighbour_recall(sv_, -sv_, 20) == 0.0


@pytest.mark.parametrize("symmetric", [True, False])
@pytest.mark.parametrize("rows", [1, 3, 8, 9, 16, 17, 64, 65, 100])  # the C loop's blocks of 8
def test_small_batch_c_loop_matches_blas(rows, symmetric, monkeypatch):
    import sv_planning.learn.packing as packing

    net = _net(features="midpoint", target="log", symmetric=symmetric)
    f = NumpyMLP(net)
    a, b = np.random.default_rng(1).uniform(-1, 2, (2, rows, 6))
    monkeypatch.setattr(packing, "PAIRS_IN_C_LOOP", 10**6)  # every row through the C loop
    got = f(a, b)
    monkeypatch.setattr(packing, "PAIRS_IN_C_LOOP", -1)  # every row through BLAS
    np.testing.assert_allclose(got, f(a, b), rtol=1e-5)


def test_interrupted_training_resumes_to_the_same_weights(tmp_path, lshape, rng):
    q1, q2, y = _toy_data(lshape, 300, rng)
    cfg = TrainConfig(hidden=(16, 16), epochs=6, batch_size=64, patience=None)
    whole = train(q1, q2, y, lshape.lower, lshape.upper, cfg, progress=False)

    def stop_after_three(record):
        if record["epoch"] == 3:
            raise KeyboardInterrupt

    state = tmp_path / "state"
    with pytest.raises(KeyboardInterrupt):
        train(
            q1,
            q2,
            y,
            lshape.lower,
            lshape.upper,
            cfg,
            progress=False,
            log=stop_after_three,
            state_dir=state,
        )
    resumed = train(q1, q2, y, lshape.lower, lshape.upper, cfg, progress=False, state_dir=state)
    assert [h["epoch"] for h in resumed.history] == list(range(1, 7))
    assert resumed.history == whole.history
    for k, v in whole.net.state_dict().items():
        torch.testing.assert_close(resumed.net.state_dict()[k], v, rtol=0, atol=0)
    other = TrainConfig(hidden=(16, 16), epochs=7, batch_size=64, patience=None)
    with pytest.raises(sv.SVPlanningError, match="another training run"):
        train(q1, q2, y, lshape.lower, lshape.upper, other, progress=False, state_dir=state)


@pytest.mark.parametrize("symmetric", [True, False])
def test_chunked_batches_match_one_pass(symmetric, monkeypatch):
    import sv_planning.learn.model as mod
    import sv_planning.learn.packing as packing

    f = NumpyMLP(_net(features="path", periodic=(3, 4, 5), symmetric=symmetric))
    a, b = np.random.default_rng(2).uniform(-1, 2, (2, 300, 6))
    monkeypatch.setattr(packing, "PAIR_ROWS_PER_PASS", 10_000)
    whole = f(a, b)
    # features 90 pairs at a time (past PAIRS_IN_C_LOOP, so BLAS), layers 64 rows a pass
    monkeypatch.setattr(mod, "CHUNK", 90)
    monkeypatch.setattr(packing, "PAIR_ROWS_PER_PASS", 64)
    np.testing.assert_allclose(f(a, b), whole, rtol=1e-6)


@pytest.mark.parametrize("kw", FEATURE_SETS)
def test_no_pairs_give_no_predictions(kw):
    f = NumpyMLP(_net(symmetric=True, **kw))
    assert f(np.zeros((0, 6)), np.zeros((0, 6))).shape == (0,)


def test_training_on_both_orders_makes_a_one_order_network_nearly_symmetric():
    # a symmetric target, and pairs all ordered with q1[0] < q2[0]: a one-order network
    # trained on them never sees the other order; trained on both orders it learns it
    rng = np.random.default_rng(0)
    lower, upper = -np.ones(3), np.ones(3)
    q1, q2 = rng.uniform(-1, 1, (2, 2000, 3))
    flip = q1[:, 0] > q2[:, 0]
    q1[flip], q2[flip] = q2[flip].copy(), q1[flip].copy()
    y = 0.05 + np.abs(q2 - q1) @ [0.3, 0.2, 0.1] + 0.05 * np.sin(2 * (q1 + q2)).sum(1) ** 2
    a, b = (torch.tensor(q, dtype=torch.float32) for q in rng.uniform(-1, 1, (2, 500, 3)))
    gaps = {}
    for both in (False, True):
        cfg = TrainConfig(hidden=(32, 32), symmetric=False, both_orders=both, epochs=20,
                          batch_size=64, lr=3e-3, patience=None, val_fraction=0.1)  # fmt: skip
        net = train(q1, q2, y, lower, upper, cfg, progress=False).net
        with torch.no_grad():
            ab, ba = net(a, b), net(b, a)
        gaps[both] = float(((ab - ba).abs() / ab).mean())
    assert gaps[True] < 0.5 * gaps[False]
