import json

import pytest

from sv_planning.cli import main
from sv_planning.learn import SVModel


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    root = tmp_path_factory.mktemp("data")
    common = [
        "--robot",
        "lshape",
        "--resolution",
        "0.05",
        "--steps",
        "10",
        "--workers",
        "1",
        "--quiet",
        "--shard-size",
        "100",
    ]
    assert (
        main(
            [
                "label",
                *common,
                "--pairs",
                "400",
                "--local-fraction",
                "0.3",
                "--out",
                str(root / "train"),
            ]
        )
        == 0
    )
    assert (
        main(["label", *common, "--pairs", "100", "--seed", "2", "--out", str(root / "test")]) == 0
    )
    assert (
        main(
            [
                "label",
                *common,
                "--pairs",
                "200",
                "--seed",
                "3",
                "--group-size",
                "20",
                "--out",
                str(root / "recall"),
            ]
        )
        == 0
    )
    return root


def test_train_then_evaluate(data, tmp_path, capsys):
    ck = tmp_path / "ck"
    assert (
        main(
            [
                "train",
                "--data",
                str(data / "train"),
                "--out",
                str(ck),
                "--recipe",
                "fast",
                "--hidden",
                "16,16",
                "--epochs",
                "3",
                "--quiet",
                "--json",
            ]
        )
        == 0
    )
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert out["checkpoint"] == str(ck) and out["epoch"] >= 1
    meta = json.loads((ck / "checkpoint.json").read_text())
    assert meta["robot"]["name"] == "lshape" and meta["label"]["resolution"] == 0.05
    assert meta["dataset"]["digest"] and len(meta["training"]["history"]) == 3
    assert (
        main(
            [
                "evaluate",
                "--model",
                str(ck),
                "--data",
                f"uniform={data / 'test'}",
                f"recall={data / 'recall'}",
                "--figures",
                str(tmp_path / "fig"),
                "--save",
                "--json",
            ]
        )
        == 0
    )
    res = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert set(res) == {"uniform", "recall"}
    assert 0 <= res["recall"]["recall@10"] <= 1 and res["recall"]["queries"] == 10
    assert res["uniform"]["rows"] == 100
    assert (tmp_path / "fig" / "figure3_histograms.png").stat().st_size > 1000
    assert (tmp_path / "fig" / "figure4_scatter.png").stat().st_size > 1000
    assert SVModel.load(ck).metrics["uniform"]["mre"] == res["uniform"]["mre"]


def test_train_on_incomplete_or_missing_data(tmp_path, capsys):
    assert main(["train", "--data", str(tmp_path), "--out", str(tmp_path / "ck")]) == 2
    assert "no manifest.json" in capsys.readouterr().err


def test_evaluate_refuses_data_of_another_robot(data, tmp_path, capsys):
    ck = tmp_path / "ck"
    assert (
        main(
            [
                "train",
                "--data",
                str(data / "train"),
                "--out",
                str(ck),
                "--recipe",
                "fast",
                "--hidden",
                "8",
                "--epochs",
                "1",
                "--quiet",
            ]
        )
        == 0
    )
    meta = json.loads((ck / "checkpoint.json").read_text())
    meta["robot"]["name"] = "other"
    (ck / "checkpoint.json").write_text(json.dumps(meta))
    capsys.readouterr()
    assert main(["evaluate", "--model", str(ck), "--data", str(data / "test")]) == 2
    assert "holds motions of 'lshape'; the model was made for 'other'" in capsys.readouterr().err


def test_train_with_a_ranking_set(data, tmp_path, capsys):
    ck = tmp_path / "ck"
    base = ["train", "--data", str(data / "train"), "--out", str(ck), "--recipe", "fast",
            "--hidden", "8", "--epochs", "2", "--quiet"]  # fmt: skip
    assert main([*base, "--rank-data", str(data / "recall"), "--rank-weight", "1.0"]) == 0
    meta = json.loads((ck / "checkpoint.json").read_text())
    assert meta["training"]["config"]["rank_weight"] == 1.0
    assert meta["dataset"]["ranking"]["spec"]["group_size"] == 20
    assert all(r["rank_loss"] >= 0 for r in meta["training"]["history"])
    capsys.readouterr()
    assert main([*base[:4], str(tmp_path / "ck2"), *base[5:], "--rank-weight", "1"]) == 2
    assert "--rank-weight needs --rank-data" in capsys.readouterr().err
    # a set whose motions do not share their start cannot rank
    assert main([*base[:4], str(tmp_path / "ck3"), *base[5:], "--rank-data", str(data / "test"),
                 "--rank-weight", "1"]) == 2  # fmt: skip
    assert "group size of at least 2" in capsys.readouterr().err


def test_train_embed_then_evaluate(data, tmp_path, capsys):
    from sv_planning.learn import EmbedModel

    ck = tmp_path / "emb"
    args = ["train", "--recipe", "embed", "--out", str(ck), "--hidden", "16", "--dim", "4",
            "--epochs", "2", "--quiet", "--json"]  # fmt: skip
    assert main([*args, "--data", str(data / "train"), "--distil", "200", "--teacher", "fast"]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert out["checkpoint"] == str(ck)
    meta = json.loads((ck / "checkpoint.json").read_text())
    assert meta["kind"] == "embed" and meta["recipe"] == "embed"
    assert meta["dataset"]["rows"] == 400 and meta["dataset"]["distilled"]["rows"] == 200
    assert meta["label"]["resolution"] == 0.05
    rc = main(["evaluate", "--model", str(ck), "--data", f"recall={data / 'recall'}",
               f"uniform={data / 'test'}", "--save", "--json"])  # fmt: skip
    assert rc == 0
    res = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert 0 <= res["recall"]["recall@10"] <= 1 and res["uniform"]["rows"] == 100
    assert EmbedModel.load(ck).metrics["uniform"]["mre"] == res["uniform"]["mre"]
    # distilled rows alone need the robot; pairwise recipes refuse the embedding's options
    assert main([*args, "--distil", "300", "--robot", "lshape", "--teacher", "fast"]) == 0
    assert main([*args[:-2], "--quiet"]) == 2
    assert "--robot with --distil" in capsys.readouterr().err
    assert main(["train", "--data", str(data / "train"), "--out", str(ck), "--dim", "4"]) == 2
    assert "--recipe embed" in capsys.readouterr().err
    assert main(["train", "--data", str(data / "train"), "--out", str(ck), "--quad", "0"]) == 2
    assert "--quad" in capsys.readouterr().err
    # the squared-distance part: its length from --quad (the recipe's 8 by default)
    assert meta["architecture"]["quad"] == 8
    quad = tmp_path / "quad"
    robot = ["--distil", "300", "--robot", "lshape", "--teacher", "fast"]
    assert main([*args[:4], str(quad), *args[5:], *robot, "--quad", "2"]) == 0
    assert json.loads((quad / "checkpoint.json").read_text())["architecture"]["quad"] == 2
    assert main([*args, *robot, "--quad", "-1"]) == 2
    assert "--quad must be >= 0" in capsys.readouterr().err
    # the L-shape's position drives the waves: 16 by default, --fourier sets them
    lshape = json.loads((quad / "checkpoint.json").read_text())["architecture"]
    assert lshape["fourier"] == 16 and lshape["invariant"] == [0, 1, 2]
    waves = tmp_path / "waves"
    assert main([*args[:4], str(waves), *args[5:], *robot, "--fourier", "3"]) == 0
    assert json.loads((waves / "checkpoint.json").read_text())["architecture"]["fourier"] == 3
    assert EmbedModel.load(waves).dim == 4 + 6
    assert main([*args, *robot, "--fourier", "-2"]) == 2
    assert "--fourier must be >= 0" in capsys.readouterr().err
    assert main(["train", "--data", str(data / "train"), "--out", str(ck), "--fourier", "4"]) == 2
    assert "--fourier" in capsys.readouterr().err
    # the coupling terms: G of 8 rows and, for a free body, H of 3 by default
    assert (lshape["coupling"], lshape["frame"]) == (8, 3)
    assert (meta["architecture"]["coupling"], meta["architecture"]["frame"]) == (8, 3)
    plain = tmp_path / "plain"
    rc = main([*args[:4], str(plain), *args[5:], *robot, "--coupling", "2", "--frame", "0"])
    assert rc == 0
    arch = json.loads((plain / "checkpoint.json").read_text())["architecture"]
    assert (arch["coupling"], arch["frame"]) == (2, 0) and EmbedModel.load(plain).coupling == 2
    for flag in ("--coupling", "--frame"):
        assert main([*args, *robot, flag, "-1"]) == 2
        assert f"{flag} must be >= 0" in capsys.readouterr().err
        assert main(["train", "--data", str(data / "train"), "--out", str(ck), flag, "2"]) == 2
        assert flag in capsys.readouterr().err


def test_train_embed_fine_tunes_with_the_ranking_term(tmp_path, capsys):
    base, tuned = tmp_path / "base", tmp_path / "tuned"
    common = ["train", "--recipe", "embed", "--robot", "iiwa14", "--teacher", "fast",
              "--epochs", "1", "--quiet"]  # fmt: skip
    base_args = ["--distil", "400", "--hidden", "8", "--dim", "3", "--quad", "0"]
    assert main([*common, *base_args, "--out", str(base)]) == 0
    rc = main([*common, "--distil", "300", "--init", str(base), "--distil-groups", "4",
               "--rank-weight", "1", "--lr", "1e-4", "--out", str(tuned)])  # fmt: skip
    assert rc == 0
    meta = json.loads((tuned / "checkpoint.json").read_text())
    assert meta["architecture"]["dim"] == 3 and meta["architecture"]["quad"] == 0  # the init's
    assert meta["architecture"]["fourier"] == 0  # an arm has no shift-invariant coordinates
    assert meta["training"]["config"]["rank_weight"] == 1
    assert meta["dataset"]["ranking_distilled"]["groups"] == 4
    assert meta["dataset"]["fine_tuned_from"] == str(base)
    assert "rank_loss" in meta["training"]["history"][0]
