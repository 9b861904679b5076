"""Each page loads in headless Chromium and draws its scene (skipped without Chromium)."""

import os

import numpy as np
import pytest

from sv_planning.planning import Box, Pose, Scene
from sv_planning.viz import (
    Page,
    VizError,
    find_chromium,
    path_page,
    save_html,
    save_png,
    sweep_page,
)

PIL = pytest.importorskip("PIL.Image", reason="Pillow reads the screenshots")

try:
    CHROMIUM = find_chromium()
except VizError:
    CHROMIUM = None
needs_chromium = pytest.mark.skipif(
    CHROMIUM is None,
    reason="headless Chromium is not installed (Debian: apt-get install chromium); "
    "the browser tests need it",
)

Q1 = np.array([-0.3, 0.0, 0.1, 0.0, 0.0, 0.0])
Q2 = np.array([0.3, 0.2, 0.2, 1.2, 0.4, 0.0])
SIZE = (480, 320)


def pixels(path):
    image = PIL.open(path).convert("RGB")
    assert image.size == SIZE
    return np.asarray(image, dtype=np.int16)


@pytest.fixture(scope="module")
def empty(tmp_path_factory):
    """A page with nothing drawn: meshcat's background, the axes and the title."""
    return pixels(save_png(Page("t"), tmp_path_factory.mktemp("empty") / "empty.png", SIZE))


def changed(a, b):
    """Fraction of pixels that differ by more than a rounding."""
    return float((np.abs(a - b).max(axis=2) > 8).mean())


@needs_chromium
def test_sweep_page_draws_its_swept_volume(lshape, tmp_path, empty):
    page = sweep_page(lshape, Q1, Q2, resolution=0.05, steps=20)
    shot = pixels(save_png(page, tmp_path / "sweep.png", SIZE))
    page.viewer["swept_volume"].set_property("visible", False)  # the page's toggle, off
    robots_only = pixels(save_png(page, tmp_path / "robots.png", SIZE))
    assert changed(robots_only, empty) > 0.02  # WebGL drew the robots, not a blank page
    assert changed(shot, robots_only) > 0.02  # and the surface around them


@needs_chromium
def test_path_page_loads_and_draws_from_its_file(lshape, tmp_path, empty):
    scene = Scene((Box("wall", Pose((0.0, 0.8, 0.0)), size=(1.0, 0.05, 1.0)),), name="wall")
    page = path_page(lshape, scene, {"a": np.stack([Q1, Q2])}, resolution=0.05, steps=10)
    html = save_html(page, tmp_path / "plan.html")
    shot = pixels(save_png(html, tmp_path / "plan.png", SIZE))
    assert changed(shot, empty) > 0.05


def test_without_chromium_a_png_says_what_is_missing(monkeypatch, tmp_path):
    monkeypatch.setenv("PATH", str(tmp_path))
    monkeypatch.delenv("SV_PLANNING_CHROMIUM", raising=False)
    with pytest.raises(VizError, match="apt-get install chromium"):
        save_png(Page("t"), tmp_path / "x.png")
    monkeypatch.setenv("SV_PLANNING_CHROMIUM", str(tmp_path / "nothing"))
    with pytest.raises(VizError, match="not an executable"):
        find_chromium()


@pytest.mark.parametrize("size", [(0, 10), (10,), "big"])
def test_bad_sizes_are_refused(size, tmp_path):
    with pytest.raises(VizError, match="size"):
        save_png(Page("t"), tmp_path / "x.png", size)


@needs_chromium
def test_a_missing_page_file_is_refused(tmp_path):
    with pytest.raises(VizError, match="not a file"):
        save_png(tmp_path / "none.html", tmp_path / "x.png")
    assert not os.path.exists(tmp_path / "x.png")


@needs_chromium
def test_the_robot_moves_along_its_path(lshape, tmp_path):
    far = np.array([0.6, 0.4, 0.3, 2.5, 0.0, 0.0])
    page = path_page(lshape, Scene(()), {"a": np.stack([Q1, far])}, swept_volumes=False)
    html = save_html(page, tmp_path / "plan.html")
    early = pixels(save_png(html, tmp_path / "early.png", SIZE, wait_ms=100))
    later = pixels(save_png(html, tmp_path / "later.png", SIZE, wait_ms=2500))
    assert changed(early, later) > 0.005  # the animation plays when the page opens
