"""``sweep --html/--png`` and ``plan --html --compare``: the pages the commands write."""

import json

import numpy as np
import pytest
from viz_helpers import read_page

from sv_planning import SweptVolumeLabeler
from sv_planning.cli import main
from sv_planning.viz import VizError, boundary_faces, find_chromium

Q1 = "0 0 0 0 0 0".split()
Q2 = "0.5 0 0 1 0 0".split()


def last_json(capsys):
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


def test_sweep_html_draws_the_cubes_the_command_counts(lshape, tmp_path, capsys):
    out = tmp_path / "sweep.html"
    args = ["sweep", "--robot", "lshape", "--q1", *Q1, "--q2", *Q2, "--resolution", "0.05"]
    assert main([*args, "--html", str(out), "--json"]) == 0
    result = last_json(capsys)
    assert result["html"] == str(out)
    page = read_page(out)
    cells = SweptVolumeLabeler(lshape, resolution=0.05).cells(
        np.array(Q1, dtype=float), np.array(Q2, dtype=float)
    )
    assert result["cells"] == len(cells)
    _, triangles = page.mesh("/meshcat/swept_volume")
    assert len(triangles) == 2 * len(boundary_faces(cells)[0])
    assert f"{result['cells']} cubes" in page.title


def test_sweep_png_without_chromium_fails_before_the_work(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))
    monkeypatch.delenv("SV_PLANNING_CHROMIUM", raising=False)
    args = [
        "sweep",
        "--robot",
        "lshape",
        "--q1",
        *Q1,
        "--q2",
        *Q2,
        "--png",
        str(tmp_path / "x.png"),
    ]
    assert main(args) == 2
    captured = capsys.readouterr()
    assert "Chromium" in captured.err and "cells" not in captured.out


def test_sweep_png_writes_a_picture(tmp_path, capsys):
    try:
        find_chromium()
    except VizError:
        pytest.skip("headless Chromium is not installed (Debian: apt-get install chromium)")
    out = tmp_path / "sweep.png"
    args = ["sweep", "--robot", "lshape", "--q1", *Q1, "--q2", *Q2, "--resolution", "0.05"]
    assert main([*args, "--png", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_plan_html_compares_two_paths(tmp_path, capsys):
    out = tmp_path / "plan.html"
    args = ["plan", "--robot", "lshape", "--scene", "window", "--metric", "sv", "--time", "2",
            "--compare", "euclidean", "--html", str(out), "--quiet", "--json"]  # fmt: skip
    assert main(args) == 0
    result = last_json(capsys)
    assert result["compare"]["metric"] == "euclidean"
    assert result["solved"] and result["compare"]["solved"]
    page = read_page(out)
    objects = page.objects()
    for name, key in (("SV′", result), ("Euclidean", result["compare"])):
        assert f"/meshcat/{name}/swept_volume" in objects
        assert any(p.startswith(f"/meshcat/{name}/robot/") for p in objects)
        assert f"{name} (" in " ".join(page.scene["legend"])
        assert f"{key['waypoints']} waypoints" in " ".join(page.scene["legend"])
    assert sum(p.startswith("/meshcat/scene/visuals/") for p in objects) > 0


def test_plan_html_without_a_path_is_an_error(tmp_path, capsys):
    out = tmp_path / "plan.html"
    args = ["plan", "--robot", "lshape", "--scene", "narrow", "--metric", "euclidean",
            "--time", "0.001", "--planner", "rrt", "--html", str(out), "--quiet"]  # fmt: skip
    code = main(args)
    err = capsys.readouterr().err
    if code == 0:  # solved in a millisecond after all: the page is there
        assert out.is_file()
    else:
        assert code == 2 and "no path to draw" in err and not out.exists()
