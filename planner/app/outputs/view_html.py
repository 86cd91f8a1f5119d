"""A meshcat scene as one self-contained HTML file: recorded commands, meshcat's viewer inlined.

meshcat's own static export (``Visualizer.static_html()``) asks its ZeroMQ server for the scene
tree. `SceneRecorder` is a meshcat window that keeps that tree itself, with the server's rules
(the last object, transform and animation of a path win; properties accumulate; delete drops a
subtree), so ``meshcat.Visualizer(window=recorder).static_html()`` works with no server, no port
and no subprocess. The page inlines meshcat's viewer (``main.min.js`` from the installed meshcat
package), replays the commands synchronously in tree order, and adds a small control bar
(play/pause, time slider, time and segment labels) that drives meshcat's own animator.

The page loads nothing: no http(s) reference appears in it (`render_page` checks). The URL
fragment sets the view: ``#t=0.8`` pauses the animation at 0.8 s; ``&ui=0`` hides the controls
(screenshots); ``&hide=robot,obstacles`` hides top-level nodes (`PageInfo.nodes`, or
meshcat's own ``Axes``); ``&grid=1`` shows meshcat's grid.
"""

from __future__ import annotations

import base64
import dataclasses
import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = ["PageInfo", "SceneRecorder", "render_page", "viewer_js"]

#: meshcat's bundle creates elements with the XHTML namespace URI; in an HTML document
#: ``document.createElement(tag)`` creates exactly those elements, without the URI in the text.
_XHTML_CREATE = 'document.createElementNS("http://www.w3.org/1999/xhtml",'
_HTML_CREATE = "document.createElement("
_URL = re.compile(r"https?://", re.IGNORECASE)


@dataclass(frozen=True)
class PageInfo:
    """What the control bar shows besides the 3-D scene.

    Attributes:
        title: the page title and the first line of the info box.
        lines: further info lines (plain text).
        duration: length of the animation [s]; 0 for a still scene (no time controls).
        segments: (start time [s], name) of each named task segment, by start time.
        camera: camera position and orbit target in the world frame [m] (z up).
        failed: the scene shows a failure (the info box is drawn in red).
        nodes: names of the scene's top-level nodes (for ``#hide=``).
    """

    title: str
    lines: tuple[str, ...] = ()
    duration: float = 0.0
    segments: tuple[tuple[float, str], ...] = ()
    camera: tuple[tuple[float, float, float], tuple[float, float, float]] = (
        (2.0, -1.6, 1.4),
        (0.4, 0.0, 0.4),
    )
    failed: bool = False
    nodes: tuple[str, ...] = ()

    def to_json(self) -> str:
        """JSON for the page's script, safe inside <script> and free of ``://``."""
        data = {
            "title": self.title,
            "lines": list(self.lines),
            "duration": self.duration,
            "segments": [[t, n] for t, n in self.segments],
            "camera": {"position": list(self.camera[0]), "target": list(self.camera[1])},
            "failed": self.failed,
            "nodes": list(self.nodes),
        }
        # "\/" is "/" in JSON and in JS strings: no "</script>" and no "http://" in the text.
        return json.dumps(data).replace("/", "\\/")


class _Node(dict):  # type: ignore[type-arg]
    """A node of the recorded scene tree (as meshcat.servers.tree.TreeNode)."""

    def __init__(self) -> None:
        super().__init__()
        self.object: bytes | None = None
        self.transform: bytes | None = None
        self.properties: list[bytes] = []
        self.animation: bytes | None = None

    def child(self, path: list[str]) -> _Node:
        node = self
        for name in path:
            node = node.setdefault(name, _Node())
        return node

    def walk(self) -> Any:
        yield self
        for v in self.values():
            yield from v.walk()


@dataclass
class SceneRecorder:
    """A meshcat window (``meshcat.Visualizer(window=...)``) that records the scene tree.

    Attributes:
        page: what `get_scene` puts in the control bar.
    """

    page: PageInfo = field(default_factory=lambda: PageInfo(title="planner"))
    _tree: _Node = field(default_factory=_Node)

    def send(self, command: Any) -> None:
        """Apply one meshcat command (``SetObject``, ``SetTransform``, ...) to the tree."""
        import umsgpack

        data = command.lower()
        path = [p for p in str(data["path"]).split("/") if p]
        blob = umsgpack.packb(data)
        kind = data["type"]
        if kind == "delete":
            if not path:
                self._tree = _Node()
            else:
                self._tree.child(path[:-1]).pop(path[-1], None)
            return
        node = self._tree.child(path)
        if kind == "set_object":
            node.object, node.properties = blob, []
        elif kind == "set_transform":
            node.transform = blob
        elif kind == "set_property":
            node.properties.append(blob)
        elif kind == "set_animation":
            node.animation = blob
        else:
            raise ValueError(f"meshcat command {kind!r} cannot be recorded")

    def commands(self) -> list[bytes]:
        """The msgpack commands that rebuild the scene, in meshcat's static-export order."""
        out: list[bytes] = []
        for node in self._tree.walk():
            if node.object is not None:
                out.append(node.object)
            out.extend(node.properties)
            if node.transform is not None:
                out.append(node.transform)
        # Animations last: their targets must exist when the viewer binds them.
        out.extend(n.animation for n in self._tree.walk() if n.animation is not None)
        return out

    def top_nodes(self) -> tuple[str, ...]:
        """Names of the nodes under ``/meshcat``."""
        return tuple(self._tree.get("meshcat", {}))

    def get_scene(self) -> str:
        """The self-contained page (what ``Visualizer.static_html()`` returns)."""
        page = dataclasses.replace(self.page, nodes=self.top_nodes())
        return render_page(self.commands(), page)


def viewer_js() -> str:
    """meshcat's viewer bundle (``main.min.js``), its XHTML namespace URIs rewritten away.

    Raises:
        RuntimeError: the installed bundle still refers to a URL after the rewrite (a meshcat
            version this module does not know).
    """
    meshcat = import_meshcat()
    src = (Path(meshcat.viewer_assets_path()) / "dist" / "main.min.js").read_text("utf-8")
    src = src.replace(_XHTML_CREATE, _HTML_CREATE)
    found = _URL.search(src)
    if found:
        raise RuntimeError(
            f"meshcat's main.min.js refers to {src[found.start() : found.start() + 60]!r}"
        )
    return src


def render_page(commands: list[bytes], page: PageInfo) -> str:
    """The HTML page that replays `commands` in meshcat's viewer, with the control bar.

    Raises:
        RuntimeError: the page would contain an http(s) reference (a bug).
    """
    cmds = ",\n".join(f'"{base64.b64encode(c).decode("ascii")}"' for c in commands)
    html = (
        _TEMPLATE.replace("@TITLE@", _escape(page.title))
        .replace("@STYLE@", _STYLE)
        .replace("@COMMANDS@", cmds)
        .replace("@PAGE@", page.to_json())
        .replace("@CONTROLS@", _CONTROLS_JS)
        .replace("@VIEWER@", viewer_js())
    )
    found = _URL.search(html)
    if found:
        raise RuntimeError(f"the view would refer to {html[found.start() : found.start() + 60]!r}")
    return html


def _escape(text: str) -> str:
    return (
        text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace(":", "&#58;")
    )


_TEMPLATE = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>@TITLE@</title>
<style>@STYLE@</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="info"></div>
<div id="bar">
<button id="play" type="button">pause</button>
<input id="time" type="range" min="0" max="1" step="0.001" value="0">
<span id="clock"></span>
<span id="segment"></span>
</div>
<script>@VIEWER@</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
var PAGE = @PAGE@;
var COMMANDS = [
@COMMANDS@
];
COMMANDS.forEach(function (b64) {
  var s = atob(b64), a = new Uint8Array(s.length);
  for (var i = 0; i < s.length; i++) a[i] = s.charCodeAt(i);
  viewer.handle_command_bytearray(a);
});
@CONTROLS@
</script>
</body>
</html>
"""

_STYLE = """
body { margin: 0; font-family: sans-serif; }
#meshcat-pane { width: 100vw; height: 100vh; overflow: hidden; }
#info { position: absolute; left: 8px; top: 8px; max-width: 60vw; padding: 6px 10px;
  background: rgba(255, 255, 255, 0.85); border-radius: 4px; font-size: 13px;
  white-space: pre-wrap; }
#info.failed { background: rgba(255, 220, 220, 0.92); color: #900; }
#info b { font-size: 14px; }
#bar { position: absolute; left: 8px; right: 8px; bottom: 8px; padding: 6px 10px;
  background: rgba(255, 255, 255, 0.85); border-radius: 4px; display: flex; gap: 10px;
  align-items: center; font-size: 13px; }
#bar button { width: 5em; }
#time { flex: 1; }
#segment { font-weight: bold; }
body.noui #info, body.noui #bar, body.noui .dg { display: none; }
"""

_CONTROLS_JS = """
(function () {
  var A = viewer.animator, dur = PAGE.duration;
  var info = document.getElementById("info");
  var bar = document.getElementById("bar");
  var slider = document.getElementById("time");
  var button = document.getElementById("play");
  var clock = document.getElementById("clock");
  var segment = document.getElementById("segment");
  var b = document.createElement("b");
  b.textContent = PAGE.title;
  info.appendChild(b);
  PAGE.lines.forEach(function (line) { info.appendChild(document.createTextNode("\\n" + line)); });
  if (PAGE.failed) info.className = "failed";
  // Camera in the world frame (z up); meshcat's camera lives in a y-up frame: (x, z, -y).
  function local(p) { return [p[0], p[2], -p[1]]; }
  var cp = local(PAGE.camera.position), ct = local(PAGE.camera.target);
  viewer.camera.position.set(cp[0], cp[1], cp[2]);
  viewer.controls.target.set(ct[0], ct[1], ct[2]);
  viewer.controls.update();
  viewer.set_dirty();
  function segmentAt(t) {
    var name = "";
    PAGE.segments.forEach(function (s) { if (t >= s[0] - 1e-9) name = s[1]; });
    return name;
  }
  function show(t) {
    slider.value = t;
    clock.textContent = "t = " + t.toFixed(2) + " / " + dur.toFixed(2) + " s";
    segment.textContent = segmentAt(t);
    button.textContent = A.playing ? "pause" : "play";
  }
  function seek(t) {
    t = Math.max(0, Math.min(dur, t));
    A.seek(t);
    A.display_progress(t);
    show(t);
  }
  if (dur > 0) {
    slider.max = dur;
    button.onclick = function () {
      if (A.playing) { A.pause(); } else {
        if (A.time >= dur - 1e-6) seek(0);
        A.play();
      }
      show(A.time);
    };
    slider.oninput = function () { seek(parseFloat(slider.value)); };
    (function follow() {
      if (A.playing) show(A.time); else button.textContent = "play";
      requestAnimationFrame(follow);
    })();
  } else {
    bar.style.display = "none";
  }
  var args = {};
  location.hash.replace(/^#/, "").split("&").forEach(function (kv) {
    var p = kv.split("=");
    if (p[0]) args[p[0]] = p.length > 1 ? p[1] : "";
  });
  if (args.ui === "0") document.body.className = "noui";
  // Scenes bring their own floor or table; meshcat's grid (10 m) only clutters them.
  if (args.grid !== "1") viewer.set_property(["Grid"], "visible", false);
  (args.hide ? args.hide.split(",") : []).forEach(function (name) {
    var path = PAGE.nodes.indexOf(name) >= 0 ? ["meshcat", name] : [name];
    viewer.set_property(path, "visible", false);
  });
  if (dur > 0 && args.t !== undefined && isFinite(parseFloat(args.t))) {
    if (!A.playing) A.play();  // binds the clips, so that seeking poses the scene
    A.pause();
    seek(parseFloat(args.t));
  } else if (dur > 0) {
    show(0);
  }
})();
"""


def import_meshcat() -> Any:
    """Import meshcat without what the recorded view never uses.

    meshcat's visualizer imports ``IPython.display`` for its notebook helpers (~0.4 s, the
    largest part of importing meshcat) and ``zmq.eventloop.ioloop`` (a pyzmq deprecation
    warning the CLI would print on every plan). IPython is deferred until meshcat's notebook
    helpers use it.
    """
    import warnings

    from planner.core.deferred import deferred

    with deferred("IPython.display", callables=("HTML",)), warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        import meshcat
    return meshcat


def meshcat_visualizer_class() -> Any:
    """Pinocchio's MeshcatVisualizer, without importing its viser visualizer's trimesh.

    ``pinocchio.visualize`` imports every visualizer; its viser one imports trimesh (~0.5 s)
    and then viser, which is not installed. When trimesh is not imported yet, that one import
    is made to fail (viser's visualizer then reports itself unavailable, as without viser) and
    trimesh is importable again afterwards.
    """
    import sys

    import_meshcat()
    if "pinocchio.visualize" not in sys.modules and "trimesh" not in sys.modules:
        sys.modules["trimesh"] = None  # type: ignore[assignment]
        try:
            import pinocchio.visualize  # noqa: F401  (imported with trimesh blocked)
        finally:
            if sys.modules.get("trimesh", 0) is None:
                del sys.modules["trimesh"]
    from pinocchio.visualize import MeshcatVisualizer

    return MeshcatVisualizer
