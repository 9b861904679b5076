"""Checkpoint files, SVModel's attributes and loading checks, against what was written."""

import json
import warnings
from pathlib import Path

import numpy as np
import pytest
import torch
from safetensors.torch import load_file, save_file

from sv_planning.learn import SVModel, load_pretrained, save_checkpoint
from sv_planning.learn.checkpoint import (
    FORMAT,
    MODELS_DIR,
    CheckpointError,
    check_robot,
    load_checkpoint,
    load_weights,
    read_checkpoint_meta,
    save_metrics,
    write_checkpoint,
)
from sv_planning.learn.model import Architecture, Normalization, SVNet
from sv_planning.robots import load_robot


def _net(dof=6, hidden=(16, 8)):
    torch.manual_seed(0)
    return SVNet(
        Architecture(dof=dof, hidden=hidden),
        Normalization(-np.ones(dof), 2 * np.ones(dof), -1.5, 0.5),
    )


def _record(robot, **changes):
    record = {"name": robot.name, "dof": robot.dof, "lower": robot.lower.tolist(),
              "upper": robot.upper.tolist(), "joint_names": list(robot.joint_names)}  # fmt: skip
    return {**record, **changes}


@pytest.fixture
def saved(tmp_path, lshape):
    net = _net()
    path = save_checkpoint(
        tmp_path / "ck", net, _record(lshape), {"resolution": 0.05, "steps": 10},
        dataset={"rows": 7}, training={"epochs": 3}, metrics={"mre": 0.25},
    )  # fmt: skip
    return path, net


def test_save_writes_safetensors_and_json_and_nothing_else(saved, lshape):
    path, net = saved
    assert sorted(p.name for p in path.iterdir()) == ["checkpoint.json", "model.safetensors"]
    meta = json.loads((path / "checkpoint.json").read_text())
    assert meta["format"] == FORMAT == "sv-planning-checkpoint/1"
    assert meta["robot"] == _record(lshape)
    assert meta["architecture"] == net.arch.to_dict()
    assert meta["normalization"] == net.norm.to_dict()
    assert meta["label"] == {"resolution": 0.05, "steps": 10}
    assert (meta["dataset"], meta["training"], meta["metrics"]) == (
        {"rows": 7},
        {"epochs": 3},
        {"mre": 0.25},
    )
    weights = load_file(path / "model.safetensors")
    assert set(weights) == set(net.state_dict())
    for k, v in net.state_dict().items():
        assert torch.equal(weights[k], v)


def test_optional_sections_default_to_empty(tmp_path, lshape):
    path = save_checkpoint(tmp_path / "ck", _net(), _record(lshape), {"steps": 10})
    meta = json.loads((path / "checkpoint.json").read_text())
    assert (meta["dataset"], meta["training"], meta["metrics"]) == ({}, {}, {})
    model = SVModel.load(path)
    assert model.metrics == {}


def test_rewriting_replaces_both_files(saved, lshape):
    path, _ = saved
    other = _net(hidden=(4,))
    write_checkpoint(path, other, {"format": FORMAT, "x": 1})
    assert json.loads((path / "checkpoint.json").read_text()) == {"format": FORMAT, "x": 1}
    assert set(load_file(path / "model.safetensors")) == set(other.state_dict())
    assert sorted(p.name for p in path.iterdir()) == ["checkpoint.json", "model.safetensors"]


def test_save_metrics_replaces_only_the_metrics(saved):
    path, _ = saved
    before = json.loads((path / "checkpoint.json").read_text())
    save_metrics(path, {"r2": 0.9})
    after = json.loads((path / "checkpoint.json").read_text())
    assert after == {**before, "metrics": {"r2": 0.9}}
    assert SVModel.load(path).metrics == {"r2": 0.9}
    assert sorted(p.name for p in path.iterdir()) == ["checkpoint.json", "model.safetensors"]


def test_save_metrics_on_an_embedding_checkpoint(tmp_path):
    import shutil

    path = tmp_path / "embed"
    shutil.copytree(MODELS_DIR / "lshape" / "embed", path)
    before = json.loads((path / "checkpoint.json").read_text())
    save_metrics(path, {"r2": 0.5})
    assert json.loads((path / "checkpoint.json").read_text()) == {**before, "metrics": {"r2": 0.5}}
    with pytest.raises(CheckpointError, match="not found"):
        save_metrics(tmp_path / "nowhere", {})


def test_read_checkpoint_meta_names_what_is_wrong(saved):
    path, _ = saved
    meta_file = path / "checkpoint.json"
    assert read_checkpoint_meta(path, FORMAT, ("robot", "label"))["label"]["steps"] == 10
    with pytest.raises(CheckpointError, match="has no 'scale' section"):
        read_checkpoint_meta(path, FORMAT, ("robot", "scale"))
    with pytest.raises(
        CheckpointError, match=r"has format 'sv-planning-checkpoint/1', expected 'other/1'"
    ):
        read_checkpoint_meta(path, "other/1", ())
    meta_file.write_text("[1, 2]")
    with pytest.raises(CheckpointError, match=r"has format None, expected"):
        read_checkpoint_meta(path, FORMAT, ())
    meta_file.write_bytes(b"\xff\xfe")
    with pytest.raises(CheckpointError, match="not valid JSON"):
        read_checkpoint_meta(path, FORMAT, ())
    meta_file.unlink()
    with pytest.raises(CheckpointError, match="is not a checkpoint: checkpoint.json not found"):
        read_checkpoint_meta(path, FORMAT, ())


def test_load_weights_checks_file_names_shapes_and_values(saved):
    path, net = saved
    fresh = _net()
    with torch.no_grad():
        for v in fresh.parameters():
            v.zero_()
    load_weights(path, fresh)
    for k, v in net.state_dict().items():
        assert torch.equal(fresh.state_dict()[k], v)
    state = load_file(path / "model.safetensors")
    key = sorted(state)[0]
    save_file({**state, key: torch.full_like(state[key], float("inf"))}, path / "model.safetensors")
    with pytest.raises(CheckpointError, match="non-finite weights"):
        load_weights(path, _net())
    save_file({**state, "extra": torch.zeros(1)}, path / "model.safetensors")
    with pytest.raises(CheckpointError, match=r"mismatch in \['extra'\]"):
        load_weights(path, _net())
    save_file({**state, key: torch.zeros(3)}, path / "model.safetensors")
    with pytest.raises(CheckpointError, match=rf"mismatch in \['{key}'\]"):
        load_weights(path, _net())
    (path / "model.safetensors").unlink()
    with pytest.raises(CheckpointError, match="has no model.safetensors"):
        load_weights(path, _net())


def test_loaded_model_attributes(saved, lshape):
    path, net = saved
    model = SVModel.load(path)
    assert model.path == path and model.robot_name == "lshape" and model.dof == 6
    assert model.lower.dtype == np.float64 and model.upper.dtype == np.float64
    np.testing.assert_array_equal(model.lower, lshape.lower)
    np.testing.assert_array_equal(model.upper, lshape.upper)
    assert model.metrics == {"mre": 0.25}
    assert model.robot_spec is None  # not recorded
    assert repr(model) == "SVModel('lshape', dof=6, hidden=16x8)"
    assert model.allow_changed_robot is False
    assert not model.net.training
    assert model.meta == json.loads((path / "checkpoint.json").read_text())
    in_memory = SVModel(net, model.meta)
    assert in_memory.path is None and in_memory.dof == 6
    meta = {**model.meta, "robot": _record(lshape, spec=lshape.spec.to_dict())}
    assert SVModel(net, meta).robot_spec == lshape.spec


def test_a_network_description_that_does_not_fit_is_refused(saved):
    path, _ = saved
    meta_file = path / "checkpoint.json"
    meta = json.loads(meta_file.read_text())
    for bad, message in (
        (
            {**meta, "architecture": {**meta["architecture"], "depth": 3}},
            "describes no valid network",
        ),
        ({**meta, "normalization": {}}, "describes no valid network"),
        ({**meta, "robot": {**meta["robot"], "dof": 5}}, "robot dof 5 and network dof 6 differ"),
        (
            {**meta, "robot": {**meta["robot"], "lower": [0.0] * 5}},
            "robot dof 6 and network dof 6 differ",
        ),
        (
            {**meta, "robot": {k: v for k, v in meta["robot"].items() if k != "dof"}},
            "robot dof None",
        ),
    ):
        meta_file.write_text(json.dumps(bad))
        with pytest.raises(CheckpointError, match=message):
            SVModel.load(path)


def test_bounds_must_agree(saved, lshape):
    path, _ = saved
    meta_file = path / "checkpoint.json"
    meta = json.loads(meta_file.read_text())
    for side in ("lower", "upper"):
        for shift, fits in ((1e-12, True), (1e-3, False)):
            bounds = list(meta["robot"][side])
            bounds[2] += shift
            meta_file.write_text(json.dumps({**meta, "robot": {**meta["robot"], side: bounds}}))
            if fits:
                SVModel.load(path, robot=lshape)
            else:
                with pytest.raises(CheckpointError, match="other bounds of 'lshape'"):
                    SVModel.load(path, robot=lshape)


def test_the_changed_robot_warning_names_the_callers_line_on_every_path(tmp_path, lshape):
    # SVModel.load, the model's check_robot and the module's check_robot reach the warning
    # through different depths of sv-planning's frames; each names the line that called it
    from sv_planning import _warn

    own = (SVModel.load.__func__, SVModel.check_robot, check_robot)
    if not all(f.__code__.co_filename.startswith(_warn.PACKAGE) for f in own):
        pytest.skip("a tool (mutation testing) runs these functions inside wrappers of its own")
    record = _record(lshape, spec=lshape.spec.to_dict(), sha256="1" * 64)
    path = save_checkpoint(tmp_path / "ck", _net(), record, {"steps": 10})
    calls = [
        lambda: SVModel.load(path, robot=lshape, allow_changed_robot=True),
        lambda: SVModel.load(path).check_robot(lshape, allow_changed_robot=True),
        lambda: check_robot(SVModel.load(path).meta, lshape, path, allow_changed_robot=True),
    ]
    for call in calls:
        with pytest.warns(UserWarning, match="used anyway") as caught:
            call()
        (w,) = caught
        assert Path(w.filename) == Path(__file__)
        assert w.lineno == call.__code__.co_firstlineno


def test_a_changed_robot_is_refused_unless_allowed_and_then_stays_allowed(tmp_path, lshape):
    record = _record(lshape, spec=lshape.spec.to_dict(), sha256="1" * 64)
    assert lshape.spec.sha256 and lshape.spec.sha256 != "1" * 64
    path = save_checkpoint(tmp_path / "ck", _net(), record, {"steps": 10})
    with pytest.raises(CheckpointError, match="changed since training; retrain"):
        SVModel.load(path, robot=lshape)
    with pytest.warns(UserWarning, match="used anyway"):
        model = SVModel.load(path, robot=lshape, allow_changed_robot=True)
    assert model.allow_changed_robot is True
    with pytest.warns(UserWarning, match="used anyway"):
        model.check_robot(lshape)  # the model's own permission
    strict = SVModel.load(path)
    with pytest.raises(CheckpointError, match="changed since training"):
        strict.check_robot(lshape)
    with pytest.warns(UserWarning, match="used anyway"):
        strict.check_robot(lshape, allow_changed_robot=True)
    # a checkpoint without a hash, or a robot without one, is compared without it
    unhashed = save_checkpoint(tmp_path / "old", _net(), _record(lshape), {"steps": 10})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        SVModel.load(unhashed, robot=lshape).check_robot(lshape)


def test_predict_shapes_and_broadcasting(saved):
    path, net = saved
    model = SVModel.load(path)
    rng = np.random.default_rng(0)
    a, b = rng.uniform(-1, 2, (5, 6)), rng.uniform(-1, 2, (5, 6))
    pairs = model.predict(a, b)
    assert pairs.shape == (5,) and pairs.dtype == np.float64
    single = model.predict(a[0], b[0])
    assert single.shape == (1,) and single[0] == pytest.approx(pairs[0], rel=1e-6)
    np.testing.assert_allclose(model.predict(a[:1], b), model.predict(np.repeat(a[:1], 5, 0), b))
    np.testing.assert_allclose(model.predict(a, b[:1]), model.predict(a, np.repeat(b[:1], 5, 0)))
    with torch.no_grad():
        ref = net(torch.tensor(a, dtype=torch.float32), torch.tensor(b, dtype=torch.float32))
    np.testing.assert_allclose(pairs, ref.numpy(), rtol=1e-4)
    from sv_planning import SVPlanningError

    with pytest.raises(SVPlanningError, match="q1 must be numeric"):
        model.predict([["x"] * 6], b)
    with pytest.raises(
        SVPlanningError, match=r"q2 must have shape \(6,\) or \(n, 6\), got \(2, 3\)"
    ):
        model.predict(a, np.zeros((2, 3)))
    with pytest.raises(SVPlanningError, match="q2 holds NaN or infinite"):
        model.predict(a, np.full((5, 6), np.inf))
    with pytest.raises(SVPlanningError, match=r"q1 must have shape"):
        model.predict(np.zeros((1, 1, 6)), b)


def test_predict_torch_is_the_network_without_gradients(saved):
    path, net = saved
    model = SVModel.load(path)
    a = torch.rand(4, 6, requires_grad=True)
    b = torch.rand(4, 6)
    out = model.predict_torch(a, b)
    assert not out.requires_grad
    with torch.no_grad():
        assert torch.equal(out, model.net(a, b))
    np.testing.assert_allclose(out.numpy(), model.predict(a.detach().numpy(), b.numpy()), rtol=1e-4)


def test_load_pretrained_by_name_or_robot_and_load_checkpoint_dispatch(lshape, panda):
    from sv_planning.learn import EmbedModel

    by_name = load_pretrained("lshape")
    assert isinstance(by_name, SVModel) and by_name.path == MODELS_DIR / "lshape" / "default"
    assert load_pretrained(lshape, "fast").path == MODELS_DIR / "lshape" / "fast"
    assert isinstance(load_pretrained("lshape", "embed"), EmbedModel)
    assert isinstance(load_checkpoint(MODELS_DIR / "panda" / "embed"), EmbedModel)
    assert isinstance(load_checkpoint(MODELS_DIR / "panda" / "fast"), SVModel)
    with pytest.raises(CheckpointError, match="made for 'lshape'"):
        load_checkpoint(MODELS_DIR / "lshape" / "fast", robot=panda)
    with pytest.raises(CheckpointError, match="made for 'lshape'"):
        load_checkpoint(MODELS_DIR / "lshape" / "embed", robot=panda)
    with pytest.raises(
        CheckpointError, match=r"available: iiwa14/default, iiwa14/embed, .*lshape/fast1"
    ):
        load_pretrained(lshape, "huge")
    with pytest.raises(CheckpointError, match="not found"):
        load_checkpoint(MODELS_DIR / "lshape" / "nowhere")


def test_one_loader_names_the_formats_it_knows(saved, tmp_path):
    from sv_planning.learn import EmbedModel

    path, _ = saved
    meta = json.loads((path / "checkpoint.json").read_text())
    (path / "checkpoint.json").write_text(json.dumps({**meta, "format": "other/1"}))
    with pytest.raises(
        CheckpointError,
        match=r"has format 'other/1', expected one of \('sv-planning-checkpoint/1', "
        r"'sv-planning-embed/1'\)",
    ):
        load_checkpoint(path)
    with pytest.raises(CheckpointError, match=r"expected 'sv-planning-embed/1'"):
        EmbedModel.load(path)
    del meta["normalization"]
    (path / "checkpoint.json").write_text(json.dumps(meta))
    with pytest.raises(CheckpointError, match="has no 'normalization' section"):
        load_checkpoint(path)


def test_models_dir_holds_every_robots_checkpoints():
    assert MODELS_DIR.is_dir()
    assert {p.name for p in MODELS_DIR.iterdir() if p.is_dir()} >= {"lshape", "iiwa14", "panda"}
    robot = load_robot("iiwa14")
    assert load_pretrained(robot, "fast1").robot_name == "iiwa14"


def test_nested_folders_are_created(tmp_path, lshape):
    path = save_checkpoint(tmp_path / "a" / "b" / "ck", _net(), _record(lshape), {"steps": 10})
    assert path == tmp_path / "a" / "b" / "ck" and SVModel.load(path).dof == 6


def test_shape_mismatches_are_named_three_at_most(saved):
    path, _ = saved
    state = load_file(path / "model.safetensors")
    assert len(state) > 3
    save_file({k: torch.zeros(1) for k in state}, path / "model.safetensors")
    with pytest.raises(CheckpointError, match="does not fit") as raised:
        load_weights(path, _net())
    order = list(_net().state_dict())  # the network's own order
    assert [k for k in order if repr(k) in str(raised.value)] == order[:3]


def test_integer_bounds_and_inputs_become_float64(saved, lshape):
    path, net = saved
    model = SVModel.load(path)
    meta = {**model.meta, "robot": _record(lshape, lower=[-1] * 6, upper=[2] * 6)}
    ints = SVModel(net, meta)
    assert ints.lower.dtype == np.float64 and ints.upper.dtype == np.float64
    np.testing.assert_array_equal(
        model.predict([[0, 1, 0, 1, 0, 1]], [[1, 1, 1, 0, 0, 0]]),
        model.predict([[0.0, 1.0, 0.0, 1.0, 0.0, 1.0]], [[1.0, 1.0, 1.0, 0.0, 0.0, 0.0]]),
    )


def test_messages_name_the_checkpoint_and_both_hashes(tmp_path, lshape, panda):
    import re

    from sv_planning.learn.checkpoint import check_robot

    record = _record(lshape, spec=lshape.spec.to_dict(), sha256="1" * 64)
    path = save_checkpoint(tmp_path / "ck", _net(), record, {"steps": 10})
    with pytest.raises(
        CheckpointError, match=re.escape(f"checkpoint {path} was made for 'lshape'")
    ):
        SVModel.load(path, robot=panda)
    mine = lshape.spec.sha256[:12]
    with pytest.raises(
        CheckpointError,
        match=rf"hashed to 1{{12}}\.\.\.; .* hashes to {mine}\.\.\.: the robot changed since training; "
        r"retrain on labels of this robot, or pass allow_changed_robot=True \(--allow-changed-robot\) "
        r"to use the checkpoint anyway$",
    ):
        SVModel.load(path, robot=lshape)
    # a checkpoint that records no dof is for no robot
    meta = {"robot": {k: v for k, v in record.items() if k != "dof"}}
    with pytest.raises(CheckpointError, match=r"made for 'lshape' \(None DOF\)"):
        check_robot(meta, lshape, "ck")


def test_a_robot_without_a_description_is_compared_without_a_hash(lshape):
    import coal
    import pinocchio as pin

    from sv_planning.learn.checkpoint import check_robot
    from sv_planning.robots.lshape import rigid_body

    robot = rigid_body("lshape", [("box", coal.Box(0.1, 0.1, 0.1), pin.SE3.Identity())])
    assert robot.spec is None
    record = _record(robot, spec=lshape.spec.to_dict(), sha256="1" * 64)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_robot({"robot": record}, robot, "ck")


def test_defaults_refuse_a_changed_robot(tmp_path, lshape, monkeypatch):
    assert load_pretrained("lshape").allow_changed_robot is False
    assert load_checkpoint(MODELS_DIR / "lshape" / "fast").allow_changed_robot is False
    record = _record(lshape, spec=lshape.spec.to_dict(), sha256="1" * 64)
    path = save_checkpoint(tmp_path / "ck", _net(), record, {"steps": 10})
    with pytest.raises(CheckpointError, match="changed since training"):
        load_checkpoint(path, lshape)
    with pytest.warns(UserWarning, match="used anyway"):
        assert load_checkpoint(path, lshape, allow_changed_robot=True).allow_changed_robot is True
    import sv_planning.learn.checkpoint as ck

    monkeypatch.setattr(ck, "MODELS_DIR", tmp_path / "empty")
    (tmp_path / "empty" / "lshape" / "default").mkdir(parents=True)  # a folder, no checkpoint
    with pytest.raises(CheckpointError, match="available: none$"):
        load_pretrained("lshape", "fast")


def test_models_dir_prefers_the_packaged_folder(tmp_path, monkeypatch):
    import importlib.resources
    from pathlib import Path

    import sv_planning.learn.checkpoint as ck

    checkout = Path(ck.__file__).resolve().parents[2] / "models"
    assert ck._models_dir() == checkout == MODELS_DIR
    (tmp_path / "models").mkdir()
    monkeypatch.setattr(importlib.resources, "files", lambda package: tmp_path)
    assert ck._models_dir() == tmp_path / "models"

    class NotAPath:  # a resource folder that is not on the file system
        def __truediv__(self, name):
            return self

        def is_dir(self):
            return True

    monkeypatch.setattr(importlib.resources, "files", lambda package: NotAPath())
    assert ck._models_dir() == checkout


def test_locked_joints_are_compared_only_between_user_robots(panda):
    from sv_planning.learn.checkpoint import check_robot
    from sv_planning.robots import example_robot_data_share

    share = example_robot_data_share()
    urdf = share / "example-robot-data/robots/panda_description/urdf/panda.urdf"
    fingers = {"panda_finger_joint1": 0.04, "panda_finger_joint2": 0.04}
    mine = load_robot(urdf, locked_joints=fingers, package_dirs=[share], name="panda")
    assert not mine.spec.is_builtin and panda.spec.is_builtin
    assert dict(mine.spec.locked_joints) != dict(panda.spec.locked_joints)
    # made for the built-in panda, recorded without a hash: a user's panda of the same
    # name, joints and bounds is accepted, whatever it locks
    built_in = {"robot": _record(panda, spec=panda.spec.to_dict())}
    check_robot(built_in, mine, "ck")
    made_by_user = {"robot": _record(mine, spec=mine.spec.to_dict())}
    check_robot(made_by_user, panda, "ck")


def test_a_model_built_in_memory_refuses_a_changed_robot_and_messages_name_the_path(saved, lshape):
    path, net = saved
    model = SVModel.load(path)
    in_memory = SVModel(net, model.meta)
    assert in_memory.allow_changed_robot is False
    # the path of a loaded model is in its messages
    import re

    bounds = json.loads((path / "checkpoint.json").read_text())
    bounds["robot"]["upper"] = [5.0] * 6
    (path / "checkpoint.json").write_text(json.dumps(bounds))
    with pytest.raises(
        CheckpointError, match=re.escape(f"checkpoint {path} was made for other bounds")
    ):
        SVModel.load(path).check_robot(lshape)


def _changed(tmp_path, lshape, folder):
    record = _record(lshape, spec=lshape.spec.to_dict(), sha256="1" * 64)
    return save_checkpoint(folder, _net(), record, {"steps": 10})


def test_load_pretrained_checks_the_robot_it_is_given(tmp_path, lshape, monkeypatch):
    import sv_planning.learn.checkpoint as ck

    monkeypatch.setattr(ck, "MODELS_DIR", tmp_path)
    _changed(tmp_path, lshape, tmp_path / "lshape" / "default")
    assert load_pretrained("lshape").robot_name == "lshape"  # a name: nothing to compare
    with pytest.raises(CheckpointError, match="changed since training"):
        load_pretrained(lshape)
    with pytest.warns(UserWarning, match="used anyway"):
        assert load_pretrained(lshape, allow_changed_robot=True).allow_changed_robot is True


def test_load_checkpoint_passes_permission_to_an_embedding(tmp_path, lshape):
    import shutil

    path = tmp_path / "embed"
    shutil.copytree(MODELS_DIR / "lshape" / "embed", path)
    meta = json.loads((path / "checkpoint.json").read_text())
    meta["robot"] = {**meta["robot"], "spec": lshape.spec.to_dict(), "sha256": "1" * 64}
    (path / "checkpoint.json").write_text(json.dumps(meta))
    with pytest.raises(CheckpointError, match="changed since training"):
        load_checkpoint(path, lshape)
    with pytest.warns(UserWarning, match="used anyway"):
        load_checkpoint(path, lshape, allow_changed_robot=True)


def test_models_dir_falls_back_to_the_packaged_path(tmp_path, monkeypatch):
    import importlib.resources

    import sv_planning.learn.checkpoint as ck

    # neither a packaged folder nor a checkout beside the package: the packaged path
    monkeypatch.setattr(importlib.resources, "files", lambda package: tmp_path / "site")
    monkeypatch.setattr(ck, "__file__", str(tmp_path / "nowhere" / "learn" / "checkpoint.py"))
    assert ck._models_dir() == tmp_path / "site" / "models"


def _one_joint_robot(tmp_path, lower=0.0, upper=1.0):
    """A slider of one prismatic joint."""
    urdf = tmp_path / f"slider{lower}{upper}.urdf"
    inertia = '<inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial>'
    urdf.write_text(
        f"""<robot name="slider"><link name="base"/>
        <link name="tip"><collision><geometry><box size="0.2 0.2 0.2"/></geometry></collision>{inertia}</link>
        <joint name="slide" type="prismatic"><parent link="base"/><child link="tip"/><axis xyz="1 0 0"/>
          <limit lower="{lower}" upper="{upper}" effort="1" velocity="1"/></joint></robot>"""
    )
    return load_robot(urdf)


def test_a_one_joint_robot_and_a_zero_bound(tmp_path):
    from sv_planning.learn.checkpoint import check_robot

    robot = _one_joint_robot(tmp_path)
    assert robot.dof == 1 and robot.lower[0] == 0.0
    record = _record(robot)
    check_robot({"robot": record}, robot, "ck")
    no_dof = {k: v for k, v in record.items() if k != "dof"}
    with pytest.raises(CheckpointError, match=r"made for 'slider' \(None DOF\)"):
        check_robot({"robot": no_dof}, robot, "ck")
    net = SVNet(Architecture(dof=1, hidden=(4,)), Normalization([0.0], [1.0], -1.5, 0.5))
    path = save_checkpoint(tmp_path / "ck", net, no_dof, {"steps": 10})
    with pytest.raises(CheckpointError, match="robot dof None and network dof 1 differ"):
        SVModel.load(path)
    # a bound of 0 must be met to a nanometre, not to numpy's default of 10 nm
    below = _one_joint_robot(tmp_path, lower=-1.0, upper=0.0)
    for side, other in (("lower", robot), ("upper", below)):
        near = _record(other)
        with pytest.raises(CheckpointError, match="other bounds"):
            check_robot({"robot": {**near, side: [5e-9]}}, other, "ck")
        check_robot({"robot": {**near, side: [5e-10]}}, other, "ck")
