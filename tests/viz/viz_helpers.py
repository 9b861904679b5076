"""Reading a page back: its title, its scripts, and the meshcat commands it replays."""

import base64
import json
from html.parser import HTMLParser

import numpy as np
import umsgpack


class _Scripts(HTMLParser):
    def __init__(self):
        super().__init__()
        self.title = None
        self.scripts = []  # (attrs, text)
        self.external = []  # tags that load something from elsewhere
        self._in = None

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag in ("script", "title"):
            self._in = (tag, attrs, [])
        if (tag == "script" and "src" in attrs) or (tag == "link" and "href" in attrs):
            self.external.append((tag, attrs))
        if tag in ("img", "iframe") and "src" in attrs:
            self.external.append((tag, attrs))

    def handle_data(self, data):
        if self._in is not None:
            self._in[2].append(data)

    def handle_endtag(self, tag):
        if self._in is not None and self._in[0] == tag:
            _, attrs, parts = self._in
            if tag == "title":
                self.title = "".join(parts)
            else:
                self.scripts.append((attrs, "".join(parts)))
            self._in = None


class ParsedPage:
    """The parts of a page file that the tests look at."""

    def __init__(self, text):
        parser = _Scripts()
        parser.feed(text)
        parser.close()
        self.title = parser.title
        self.scripts = parser.scripts
        self.external = parser.external
        (scene,) = [t for a, t in parser.scripts if a.get("id") == "sv-planning-scene"]
        self.scene = json.loads(scene)
        self.commands = [umsgpack.unpackb(base64.b64decode(c)) for c in self.scene["commands"]]

    def objects(self):
        """set_object commands by path."""
        return {c["path"]: c["object"] for c in self.commands if c["type"] == "set_object"}

    def transforms(self):
        """set_transform matrices (4, 4) by path."""
        return {
            c["path"]: np.array(c["matrix"], dtype=float).reshape(4, 4).T
            for c in self.commands
            if c["type"] == "set_transform"
        }

    def animation(self):
        (anim,) = [c for c in self.commands if c["type"] == "set_animation"]
        return anim

    def mesh(self, path):
        """(vertices, triangles) of the TriangularMeshGeometry at ``path``."""
        geometry = self.objects()[path]["geometries"][0]
        attrs = geometry["data"]["attributes"]
        vertices = _array(attrs["position"]["array"], np.float32).reshape(-1, 3)
        triangles = _array(geometry["data"]["index"]["array"], np.uint32).reshape(-1, 3)
        return vertices, triangles


def _array(value, dtype):
    if isinstance(value, umsgpack.Ext):
        return np.frombuffer(value.data, dtype=dtype)
    return np.asarray(value, dtype=dtype)


def read_page(path):
    with open(path, encoding="utf-8") as f:
        return ParsedPage(f.read())
