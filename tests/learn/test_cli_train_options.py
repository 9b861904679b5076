"""Options of `label`, `train` and the robot options no other test reaches, by their effect."""

import json
from pathlib import Path

import numpy as np
import pytest
import torch
from safetensors.torch import load_file

import sv_planning as sv
from sv_planning.cli import build_parser, main
from sv_planning.cli._common import load
from sv_planning.learn import load_dataset


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    out = tmp_path_factory.mktemp("data") / "d"
    args = ["label", "--robot", "lshape", "--pairs", "160", "--resolution", "0.1", "--steps",
            "5", "--workers", "1", "--quiet", "--out", str(out)]  # fmt: skip
    assert main(args) == 0
    return out


def _train(data, out, *extra):
    args = ["train", "--data", str(data), "--out", str(out), "--hidden", "8", "--epochs", "1",
            "--quiet", *extra]  # fmt: skip
    assert main(args) == 0
    return json.loads((Path(out) / "checkpoint.json").read_text())


# what each recipe is documented to be (docs/learning.md; the paper for "paper"): input
# features, symmetry, target
RECIPES = {
    "default": ("midpoint", True, "log"),
    "paper": ("pair", False, "linear"),
    "fast1": ("midpoint", False, "log"),
}


@pytest.mark.parametrize("recipe", RECIPES)
def test_train_recipes_reach_the_checkpoint(recipe, data, tmp_path):
    meta = _train(data, tmp_path / recipe, "--recipe", recipe)
    arch = meta["architecture"]
    assert (arch["features"], arch["symmetric"], arch["target"]) == RECIPES[recipe]
    assert meta["training"]["recipe"] == recipe and arch["hidden"] == [8]
    if recipe == "fast1":  # one order evaluated, both orders trained on
        assert meta["training"]["config"]["both_orders"] is True


def test_train_rows_features_seed_and_device(data, tmp_path):
    meta = _train(data, tmp_path / "a", "--rows", "100", "--features", "trig", "--seed", "3",
                  "--device", "cpu")  # fmt: skip
    assert meta["dataset"]["rows"] == 100
    assert meta["training"]["train_rows"] + meta["training"]["val_rows"] == 100
    assert meta["architecture"]["features"] == "trig"
    assert meta["architecture"]["periodic"] == [3, 4, 5]  # the L's angles
    assert meta["training"]["config"]["seed"] == 3 and meta["training"]["device"] == "cpu"
    # the seed decides the weights: the same seed, the same network; another, another
    _train(data, tmp_path / "b", "--rows", "100", "--features", "trig", "--seed", "3")
    _train(data, tmp_path / "c", "--rows", "100", "--features", "trig", "--seed", "4")
    a, b, c = (load_file(tmp_path / n / "model.safetensors") for n in "abc")
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert not all(torch.equal(a[k], c[k]) for k in a)


@pytest.mark.skipif(torch.cuda.is_available(), reason="checks the refusal without CUDA")
def test_train_device_cuda_without_cuda_is_refused(data, tmp_path, capsys):
    args = ["train", "--data", str(data), "--out", str(tmp_path / "x"), "--hidden", "8",
            "--epochs", "1", "--quiet", "--device", "cuda"]  # fmt: skip
    assert main(args) == 2
    assert "CUDA is not available" in capsys.readouterr().err


def test_label_local_scale_bounds_the_short_motions(tmp_path):
    lshape = sv.load_robot("lshape")
    span = lshape.upper - lshape.lower
    largest = {}
    for scale in (0.02, 0.2):
        out = tmp_path / str(scale)
        args = ["label", "--robot", "lshape", "--pairs", "60", "--resolution", "0.1", "--steps",
                "3", "--workers", "1", "--quiet", "--local-fraction", "1", "--local-scale",
                str(scale), "--out", str(out)]  # fmt: skip
        assert main(args) == 0
        ds = load_dataset(out)
        assert ds.local.all()
        moved = np.abs(ds.q2 - ds.q1) / span
        assert moved.max() <= scale + 1e-12
        largest[scale] = moved.max()
        assert json.loads((out / "manifest.json").read_text())["spec"]["local_scale"] == scale
    assert largest[0.2] > 5 * largest[0.02]


def test_srdf_and_package_dir_reach_the_robot():
    share = sv.robots.example_robot_data_share()
    panda = share / "example-robot-data/robots/panda_description"
    parser = build_parser()
    base = ["sweep", "--q1", "0", "--q2", "0", "--robot", str(panda / "urdf/panda.urdf")]
    with_srdf = load(parser.parse_args([*base, "--srdf", str(panda / "srdf/panda.srdf"),
                                        "--package-dir", str(share)]))  # fmt: skip
    without = load(parser.parse_args([*base, "--package-dir", str(share)]))
    assert with_srdf.dof == without.dof == 9  # nothing locked from the command line
    # the SRDF's disabled pairs are gone
    assert len(with_srdf.collision_model.collisionPairs) < len(
        without.collision_model.collisionPairs
    )
    expected = sv.load_robot(panda / "urdf/panda.urdf", srdf=panda / "srdf/panda.srdf",
                             package_dirs=[share])  # fmt: skip
    assert len(with_srdf.collision_model.collisionPairs) == len(
        expected.collision_model.collisionPairs
    )
    # the meshes are found through --package-dir
    assert with_srdf.geometry_names() == expected.geometry_names()


def test_demo_seed_draws_the_labeled_motions(monkeypatch):
    import sv_planning.demo as demo

    labeled = []
    real = demo.label_versus_network

    def recording(pairs, rng, quiet):
        labeled.append(real(pairs, rng, quiet))
        raise _Stop  # the planning part is demo's own test's

    monkeypatch.setattr(demo, "label_versus_network", recording)
    for seed in (1, 1, 2):
        with pytest.raises(_Stop):
            main(["demo", "--pairs", "2", "--seed", str(seed), "--quiet"])
    sv_mean = [[r["sv_mean"] for r in run] for run in labeled]
    assert sv_mean[0] == sv_mean[1]  # the same seed labels the same motions
    assert all(a != b for a, b in zip(sv_mean[0], sv_mean[2]))  # another seed, other ones


class _Stop(Exception):
    pass
