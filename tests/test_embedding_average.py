"""benchmarks.research.embedding_average: recall@10 of networks and of their mean SV′."""

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from benchmarks.research import embedding_average as average
from sv_planning.learn.checkpoint import load_pretrained
from sv_planning.learn.dataset import DatasetSpec, build_dataset, load_dataset
from sv_planning.learn.metrics import neighbour_recall

root = Path(__file__).parents[1]


def test_the_mean_of_two_networks_is_scored_on_the_held_out_groups(tmp_path, monkeypatch, capsys):
    folder = tmp_path / "lshape" / "recall-uniform"
    build_dataset(DatasetSpec("lshape", 1000, 4, local_fraction=0.0, group_size=200), folder,
                  progress=False)  # fmt: skip
    motions = DatasetSpec("lshape", 20, 2, local_fraction=0.0)  # a motion set: left out
    build_dataset(motions, tmp_path / "lshape" / "test-uniform", progress=False)
    models = [str(root / "models" / "lshape" / m) for m in ("embed", "fast")]
    argv = ["embedding_average.py", "--robot", "lshape", "--models", ",".join(models),
            "--data", str(tmp_path), "--json"]  # fmt: skip
    monkeypatch.setattr(sys, "argv", argv)
    average.main()
    out = capsys.readouterr().out.strip().splitlines()
    report = json.loads(out[-1])
    assert report["groups"] == {"recall-uniform": 5}
    rows = report["recall@10"]
    assert list(rows) == [*models, " + ".join(models)]
    ds = load_dataset(folder)
    preds = [load_pretrained("lshape", m).predict(ds.q1, ds.q2) for m in ("embed", "fast")]
    assert rows[models[1]]["recall-uniform"] == pytest.approx(
        neighbour_recall(ds.sv, preds[1], 200)
    )
    mean = neighbour_recall(ds.sv, np.mean(preds, 0), 200)
    assert rows[" + ".join(models)]["recall-uniform"] == pytest.approx(mean)
    assert sum(line.startswith("| ") for line in out) == 1 + 3


def test_one_network_is_refused(monkeypatch, capsys):
    argv = ["embedding_average.py", "--models", str(root / "models" / "lshape" / "embed")]
    monkeypatch.setattr(sys, "argv", argv)
    with pytest.raises(SystemExit) as exc:
        average.main()
    assert exc.value.code == 2 and "at least two" in capsys.readouterr().err
