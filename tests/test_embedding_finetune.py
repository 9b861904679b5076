"""benchmarks.research.embedding_finetune: configs fine-tune, are scored on validation groups, the
best is chosen by them alone and tested on the held-out groups."""

import json
import sys
from pathlib import Path

import pytest

from benchmarks.research import embedding_finetune as bench
from sv_planning.errors import SVPlanningError

MODEL = Path(__file__).parents[1] / "models" / "lshape" / "embed"


def test_quick_run_chooses_on_validation_and_tests_the_choice(monkeypatch, capsys, tmp_path):
    argv = ["embedding_finetune.py", "--robot", "lshape", "--init", str(MODEL), "--quick",
            "--configs", "2:1:20,8:1:20", "--test", "--out", str(tmp_path), "--json"]  # fmt: skip
    monkeypatch.setattr(sys, "argv", argv)
    bench.main()
    out = capsys.readouterr().out.strip().splitlines()
    report = json.loads(out[-1])
    configs = report["configs"]
    assert list(configs) == ["w2-e1-g20", "w8-e1-g20"]
    best = max(configs.values(), key=lambda r: r["uniform"])["uniform"]
    assert configs[report["chosen"]]["uniform"] == best
    for r in list(configs.values()) + list(report["validation"].values()):
        assert 0 <= r["uniform"] <= 1 and 0 <= r["short"] <= 1
    assert set(report["test"]) >= {"recall-uniform", "recall-short-large"}
    d = report["test"]["recall-uniform"]
    assert abs(d["embed - fast"]["difference"] - (d["embed"] - d["fast"])) < 1e-9
    # each network written as a checkpoint that loads, marked as fine-tuned from the init
    from sv_planning.learn.embed_model import EmbedModel

    for name in configs:
        m = EmbedModel.load(tmp_path / f"lshape-{name}")
        assert m.meta["dataset"]["fine_tuned_from"] == str(MODEL)
    assert any("(chosen)" in line for line in out)


def test_bad_configs_are_refused():
    assert bench.parse_configs("4:2:2000,16:4:4000") == [(4.0, 2, 2000), (16.0, 4, 4000)]
    for bad in ("4:2", "x:2:20", "0:2:20", "4:0:20", "4:2:1", "4:2:20:1", ""):
        with pytest.raises(SVPlanningError):
            bench.parse_configs(bad)


def test_an_init_of_another_robot_is_refused(monkeypatch, capsys):
    argv = ["embedding_finetune.py", "--robot", "panda", "--init", str(MODEL), "--quick"]
    monkeypatch.setattr(sys, "argv", argv)
    with pytest.raises(SystemExit):
        bench.main()
    assert "not 'panda'" in capsys.readouterr().err


def test_score_alone_scores_checkpoints_without_fine_tuning(monkeypatch, capsys):
    argv = ["embedding_finetune.py", "--robot", "lshape", "--score", str(MODEL), "--quick",
            "--json"]  # fmt: skip
    monkeypatch.setattr(sys, "argv", argv)
    bench.main()
    out = capsys.readouterr().out.strip().splitlines()
    report = json.loads(out[-1])
    assert report["configs"] == {} and "chosen" not in report and "init" not in report["validation"]
    r = report["scored"][str(MODEL)]
    assert 0 < r["uniform"] <= 1 and 0 < r["short"] <= 1
    # the same network scores the same as when it is the init of a fine-tuning run
    from sv_planning.learn.embed_model import EmbedModel

    groups = bench.validation_groups("lshape", 20, 10)
    assert r == bench.score(EmbedModel.load(MODEL).predict, groups)


def test_neither_init_nor_score_is_refused(monkeypatch, capsys):
    monkeypatch.setattr(sys, "argv", ["embedding_finetune.py", "--robot", "lshape", "--quick"])
    with pytest.raises(SystemExit):
        bench.main()
    assert "--init" in capsys.readouterr().err


def test_a_corrupt_held_out_set_is_refused_before_any_fine_tuning(monkeypatch, capsys, tmp_path):
    folder = tmp_path / "lshape" / "recall-uniform"
    folder.mkdir(parents=True)
    (folder / "manifest.json").write_text("{not json")
    monkeypatch.setattr(bench, "fine_tune", lambda *a, **kw: pytest.fail("fine-tuned first"))
    argv = ["embedding_finetune.py", "--robot", "lshape", "--init", str(MODEL), "--test",
            "--data", str(tmp_path), "--configs", "2:1:20"]  # fmt: skip
    monkeypatch.setattr(sys, "argv", argv)
    with pytest.raises(SystemExit):
        bench.main()
    assert "recall-uniform" in capsys.readouterr().err
    assert (folder / "manifest.json").read_text() == "{not json"  # nothing written over it
