"""Public learning names and options that no other test reaches, each checked by its effect."""

import json

import numpy as np
import pytest
import torch

import sv_planning as sv
from sv_planning.learn.dataset import DatasetError, DatasetSpec, build_dataset, load_dataset

SPEC = DatasetSpec(robot="lshape", pairs=60, seed=5, resolution=0.1, steps=5, shard_size=20)


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    out = tmp_path_factory.mktemp("data") / "d"
    build_dataset(SPEC, out, workers=1, progress=False)
    return out


def test_predict_torch_agrees_with_predict(rng):
    model = sv.load_pretrained("lshape", "fast")
    robot = sv.load_robot("lshape")
    q1, q2 = robot.sample_uniform(16, rng), robot.sample_uniform(16, rng)
    out = model.predict_torch(torch.as_tensor(q1, dtype=torch.float32),
                              torch.as_tensor(q2, dtype=torch.float32))  # fmt: skip
    assert isinstance(out, torch.Tensor) and out.shape == (16,) and not out.requires_grad
    # a second code path: predict's C loop, whose float16 weights move SV′ by 0.06 % at
    # most (sv_planning/learn/model.py); predict_torch runs the float32 network itself
    np.testing.assert_allclose(out.numpy(), model.predict(q1, q2), rtol=1e-3)
    assert (out > 0).all()


def test_labeler_version_is_recorded_and_guards_a_resume(built, tmp_path):
    manifest = json.loads((built / "manifest.json").read_text())
    assert manifest["labeler_version"] == sv.LABELER_VERSION
    assert isinstance(sv.LABELER_VERSION, str) and sv.LABELER_VERSION
    # a folder labeled by another version of the labeler is not added to
    other = tmp_path / "other"
    build_dataset(SPEC, other, workers=1, progress=False)
    path = other / "manifest.json"
    old = json.loads(path.read_text())
    old["labeler_version"] = sv.LABELER_VERSION + "-old"
    old["complete"] = False
    path.write_text(json.dumps(old))
    with pytest.raises(DatasetError, match=f"labeler version '{sv.LABELER_VERSION}-old'"):
        build_dataset(SPEC, other, workers=1, progress=False)


def test_load_dataset_without_verify_skips_the_checksums(built, tmp_path):
    import shutil

    copy = tmp_path / "copy"
    shutil.copytree(built, copy)
    path = copy / "manifest.json"
    manifest = json.loads(path.read_text())
    manifest["shards"]["shard-00001.npz"]["sha256"] = "0" * 64  # as if the shard had changed
    path.write_text(json.dumps(manifest))
    with pytest.raises(DatasetError, match="does not match its checksum"):
        load_dataset(copy)
    unverified, original = load_dataset(copy, verify=False), load_dataset(built)
    np.testing.assert_array_equal(unverified.sv, original.sv)
    np.testing.assert_array_equal(unverified.q1, original.q1)
    (copy / "shard-00002.npz").unlink()  # a missing shard is refused all the same
    with pytest.raises(DatasetError, match="missing shard shard-00002.npz"):
        load_dataset(copy, verify=False)
