"""A PNG of a page: a screenshot by headless Chromium.

The page draws with WebGL; without a GPU, Chromium renders it with SwiftShader, its
software GL. There is no fallback renderer: a PNG is a picture of the same page.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

from .page import Page, VizError, save_html

#: Names looked for on PATH, in order, when neither ``chromium=`` nor the environment
#: variable ``SV_PLANNING_CHROMIUM`` names the browser.
CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")


def find_chromium(chromium: str | os.PathLike | None = None) -> str:
    """The Chromium to take screenshots with.

    Raises:
        VizError: none found (names what was looked for and how to install it).
    """
    given = chromium or os.environ.get("SV_PLANNING_CHROMIUM")
    if given:
        path = shutil.which(os.fspath(given))
        if path is None:
            raise VizError(f"Chromium {os.fspath(given)!r} is not an executable file")
        return path
    for name in CHROMIUM_NAMES:
        path = shutil.which(name)
        if path:
            return path
    raise VizError(
        "a PNG needs headless Chromium, and none was found (looked for "
        f"{', '.join(CHROMIUM_NAMES)} on PATH and SV_PLANNING_CHROMIUM); install it "
        "(Debian: apt-get install chromium) or write --html and open that instead"
    )


def save_png(
    page: Page | str | os.PathLike,
    file: str | os.PathLike,
    size: tuple[int, int] = (1280, 800),
    *,
    chromium: str | os.PathLike | None = None,
    wait_ms: int = 4000,
    timeout: float = 120.0,
) -> Path:
    """Write a screenshot of ``page`` (a :class:`Page` or an HTML file) to ``file``.

    Args:
        page: the page, or the path of a page written by :func:`save_html`.
        file: the PNG to write.
        size: width and height in pixels.
        chromium: the browser (default: ``SV_PLANNING_CHROMIUM``, then PATH).
        wait_ms: the page's (virtual) time to draw before the shot, in milliseconds.
        timeout: seconds to wait for the browser.

    Raises:
        VizError: no Chromium, a bad size, or a browser that wrote no picture.
    """
    try:
        width, height = (int(v) for v in size)
    except (TypeError, ValueError) as exc:
        raise VizError(f"size must be (width, height) in pixels, got {size!r}") from exc
    if not (16 <= width <= 8192 and 16 <= height <= 8192):
        raise VizError(f"size must be (width, height) of 16 to 8192 pixels, got {size!r}")
    exe = find_chromium(chromium)
    out = Path(file).resolve()
    with tempfile.TemporaryDirectory(prefix="sv-planning-png-") as tmp:
        if isinstance(page, Page):
            source = save_html(page, Path(tmp) / "page.html")
        else:
            source = Path(page).resolve()
            if not source.is_file():
                raise VizError(f"no page to take a picture of: {source} is not a file")
        args = [
            exe,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--use-gl=angle",
            "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
            f"--user-data-dir={Path(tmp) / 'profile'}",
            f"--window-size={width},{height}",
            f"--virtual-time-budget={int(wait_ms)}",
            f"--screenshot={out}",
            source.as_uri(),
        ]
        try:
            out.unlink(missing_ok=True)
            proc = subprocess.run(args, capture_output=True, text=True, timeout=timeout)
        except subprocess.TimeoutExpired as exc:
            raise VizError(f"Chromium took more than {timeout:g} s to draw {source}") from exc
        except OSError as exc:
            raise VizError(f"cannot run Chromium {exe}: {exc}") from exc
    if not out.is_file() or out.stat().st_size == 0:
        raise VizError(
            f"Chromium ({exe}) wrote no screenshot to {out} (exit {proc.returncode}): "
            f"{proc.stderr.strip()[-800:]}"
        )
    return out
