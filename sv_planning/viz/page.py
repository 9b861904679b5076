"""`Page`: a meshcat scene recorded in Python and written as one offline HTML file.

meshcat's own static export asks its ZMQ server for the scene, so it needs the server
running in a subprocess. A :class:`Page` is instead the viewer's *window* itself: it takes
the commands a ``meshcat.Visualizer`` sends (``set_object``, ``set_transform``,
``set_property``, ``set_animation``), keeps the latest of each per scene path the way the
server does, and writes them into a page beside meshcat's viewer JavaScript (the
``main.min.js`` that ships inside the meshcat package). The page needs no server and
no network: open the file in a browser.

In the file, the commands are a JSON list of base64 msgpack blobs in
``<script id="sv-planning-scene" type="application/json">``, replayed in order by
``viewer.handle_command_bytearray`` when the page loads.
"""

from __future__ import annotations

import base64
import html
import json
import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import SVPlanningError


class VizError(SVPlanningError):
    """A page that cannot be built or written: meshcat or Chromium missing, bad input."""


def require_meshcat():
    """The ``meshcat`` module, or a VizError that says how to install it."""
    return _meshcat()[0]


def _meshcat():
    try:
        with warnings.catch_warnings():
            # meshcat's server module, which a page never starts, imports a pyzmq relic
            warnings.filterwarnings("ignore", "zmq.eventloop.ioloop", DeprecationWarning)
            import meshcat
        import umsgpack
    except ImportError as exc:
        raise VizError(
            "sv_planning.viz needs meshcat (and its u-msgpack-python); install it with "
            "`pip install 'sv-planning[viz]'`"
        ) from exc
    return meshcat, umsgpack


@dataclass
class _Node:
    object: bytes | None = None
    properties: list[bytes] = field(default_factory=list)
    transform: bytes | None = None


class Page:
    """A 3D scene for one HTML page; draw into :attr:`viewer` as into a meshcat viewer.

    Args:
        title: the page's title, shown in the browser tab and over the scene.
        legend: lines shown under the title.

    Attributes:
        viewer: a ``meshcat.Visualizer`` whose commands this page records.
        objects: the scene paths that hold an object, in the order they were set.
    """

    def __init__(self, title: str, legend=()):
        meshcat, self._msgpack = _meshcat()
        self.title = str(title)
        self.legend = [str(line) for line in legend]
        self._nodes: dict[str, _Node] = {}
        self._animation: bytes | None = None
        #: what the page shows, in numbers (cube counts, faces, object paths)
        self.info: dict = {}
        self.viewer = meshcat.Visualizer(window=self)
        # meshcat's 20 m grid: headless Chromium's software GL drops the lines that pass
        # behind the camera, which leaves a stray patch of grid in every screenshot; the
        # Scene ▸ Grid box of the page turns it on
        self.viewer["/Grid"].set_property("visible", False)

    # ---- the window protocol of meshcat.Visualizer -------------------------------------

    def send(self, command) -> None:
        """Record one meshcat command (what ``meshcat.Visualizer`` calls)."""
        data = command.lower()
        kind, path = data["type"], data.get("path", "")
        blob = self._msgpack.packb(data)
        if kind == "set_animation":
            self._animation = blob
            return
        if kind == "delete":
            for key in [k for k in self._nodes if k == path or k.startswith(path + "/")]:
                del self._nodes[key]
            return
        node = self._nodes.setdefault(path, _Node())
        if kind == "set_object":
            node.object = blob
            node.properties = []
        elif kind == "set_transform":
            node.transform = blob
        elif kind == "set_property":
            node.properties.append(blob)
        else:  # pragma: no cover - meshcat's other commands need a live viewer
            raise VizError(f"a page cannot record meshcat's {kind!r} command")

    # ---- what the page holds -----------------------------------------------------------

    @property
    def objects(self) -> list[str]:
        """Scene paths that hold an object (e.g. ``/meshcat/swept_volume``)."""
        return [path for path, node in self._nodes.items() if node.object is not None]

    def commands(self) -> list[bytes]:
        """The msgpack commands that rebuild the scene, in the order the page replays them.

        Objects and their properties come before transforms of the same path, and the
        animation, which names its objects, comes last.
        """
        out = []
        for node in self._nodes.values():
            if node.object is not None:
                out.append(node.object)
            out.extend(node.properties)
            if node.transform is not None:
                out.append(node.transform)
        if self._animation is not None:
            out.append(self._animation)
        return out

    def html(self) -> str:
        """The page as one self-contained HTML document."""
        meshcat, _ = _meshcat()
        script = Path(meshcat.viewer_assets_path()) / "dist" / "main.min.js"
        try:
            viewer_js = script.read_text(encoding="utf-8")
        except OSError as exc:  # pragma: no cover - a broken meshcat install
            raise VizError(f"meshcat's viewer script is missing: {script}") from exc
        scene = {
            "title": self.title,
            "legend": self.legend,
            "objects": self.objects,
            "commands": [base64.b64encode(c).decode("ascii") for c in self.commands()],
        }
        # "</" would end the script element early; JSON allows "<\/" for it
        scene_json = json.dumps(scene).replace("</", "<\\/")
        heading = "".join(
            [f"<h1>{html.escape(self.title)}</h1>"]
            + [f"<p>{html.escape(line)}</p>" for line in self.legend]
        )
        return _TEMPLATE.format(
            title=html.escape(self.title),
            heading=heading,
            viewer_js=viewer_js,
            scene_json=scene_json,
        )


def save_html(page: Page, file: str | os.PathLike) -> Path:
    """Write ``page`` to ``file`` (UTF-8 HTML that opens offline); returns the path.

    Raises:
        VizError: ``page`` is not a :class:`Page`, or the file cannot be written.
    """
    if not isinstance(page, Page):
        raise VizError(f"save_html takes a Page (from sweep_page or path_page), got {page!r}")
    path = Path(file)
    text = page.html()
    try:
        tmp = path.with_name(path.name + ".part")
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)
    except OSError as exc:
        raise VizError(f"cannot write the page to {path}: {exc}") from exc
    return path


_TEMPLATE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#sv-planning-title {{
  position: absolute; top: 8px; left: 10px; max-width: 60vw; padding: 6px 10px;
  font: 14px/1.35 sans-serif; color: #1a1a1a; background: rgba(255, 255, 255, 0.75);
  border-radius: 4px; pointer-events: none;
}}
#sv-planning-title h1 {{ font-size: 16px; margin: 0 0 2px 0; }}
#sv-planning-title p {{ margin: 0; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="sv-planning-title">{heading}</div>
<script>
{viewer_js}
</script>
<script id="sv-planning-scene" type="application/json">{scene_json}</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
(function () {{
  var scene = JSON.parse(document.getElementById("sv-planning-scene").textContent);
  scene.commands.forEach(function (text) {{
    var raw = atob(text), bytes = new Uint8Array(raw.length);
    for (var i = 0; i < raw.length; i++) bytes[i] = raw.charCodeAt(i);
    viewer.handle_command_bytearray(bytes);
  }});
}})();
</script>
</body>
</html>
"""
