import json

import pytest

from sv_planning.cli import main


def test_sweep_prints_volume_and_json(capsys):
    code = main(
        [
            "sweep",
            "--robot",
            "lshape",
            "--q1",
            *"0 0 0 0 0 0".split(),
            "--q2",
            *"0.5 0 0 1 0 0".split(),
            "--resolution",
            "0.05",
            "--json",
        ]
    )
    assert code == 0
    out = capsys.readouterr().out
    result = json.loads(out.strip().splitlines()[-1])
    assert result["robot"] == "lshape"
    assert result["sv"] == pytest.approx(result["cells"] * 0.05**3)
    assert result["sv"] > 0.009


def test_sweep_bad_input_exit_2(capsys):
    code = main(["sweep", "--robot", "lshape", "--q1", "0", "--q2", "0"])
    assert code == 2
    assert "shape (6,)" in capsys.readouterr().err


def test_sweep_unknown_robot(capsys):
    assert main(["sweep", "--robot", "kuka", "--q1", "0", "--q2", "0"]) == 2
    assert "unknown robot 'kuka'" in capsys.readouterr().err


def test_demo_labels_every_robot(capsys):
    assert (
        main(["demo", "--pairs", "3", "--resolution", "0.05", "--steps", "10", "--quiet", "--json"])
        == 0
    )
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert set(result) == {"lshape", "iiwa14", "panda"}
    assert all(len(v["sv"]) == 3 and min(v["sv"]) > 0 for v in result.values())
