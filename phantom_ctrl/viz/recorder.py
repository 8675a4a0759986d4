"""SceneRecorder: an offline Meshcat window that records a scene and renders static HTML.

A ``meshcat.Visualizer`` sends every command to its *window*. The recorder is such a window
without a server: it keeps the scene tree the way meshcat's ZMQ server does (an object
replaces the node's object and properties; transforms and animations overwrite) and renders
it as one self-contained HTML page with the three.js bundle shipped inside the meshcat
package, so the page opens in a browser from ``file://`` without any network.
"""

from __future__ import annotations

import base64
import html as _html
from pathlib import Path
from typing import Any

__all__ = ["SceneRecorder", "meshcat_bundle"]

_PAGE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title>
<style>body {{ margin: 0; }} #meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
</style></head>
<body>
<div id="meshcat-pane"></div>
<script>
{bundle}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
var commands = [
{commands}
];
for (var i = 0; i < commands.length; i++) {{
  var raw = atob(commands[i]);
  var bytes = new Uint8Array(raw.length);
  for (var j = 0; j < raw.length; j++) {{ bytes[j] = raw.charCodeAt(j); }}
  viewer.handle_command_bytearray(bytes);
}}
</script>
</body>
</html>
"""


class _Node:
    """One node of the recorded scene tree (lowered, msgpack-ready commands)."""

    def __init__(self) -> None:
        self.object: dict[str, Any] | None = None
        self.properties: list[dict[str, Any]] = []
        self.transform: dict[str, Any] | None = None
        self.animation: dict[str, Any] | None = None


class SceneRecorder:
    """A serverless Meshcat window: records commands, renders a self-contained HTML page.

    Use :meth:`visualizer` to get a ``meshcat.Visualizer`` that draws into the recorder;
    ``visualizer().static_html()`` then works without a server, like :meth:`html`.
    """

    def __init__(self) -> None:
        self._nodes: dict[str, _Node] = {}

    def visualizer(self) -> Any:
        """A ``meshcat.Visualizer`` whose commands go to this recorder."""
        import meshcat

        return meshcat.Visualizer(window=self)

    # ---------------------------------------------------------------- window protocol
    def send(self, command: Any) -> None:
        """Record one meshcat command (``SetObject``, ``SetTransform``, ...)."""
        data = command.lower()
        kind, path = data["type"], data["path"]
        if kind == "delete":
            self._delete(path)
            return
        node = self._nodes.setdefault(path, _Node())
        if kind == "set_object":
            node.object, node.properties = data, []
        elif kind == "set_transform":
            node.transform = data
        elif kind == "set_property":
            node.properties.append(data)
        elif kind == "set_animation":
            node.animation = data
        else:
            raise ValueError(f"unsupported meshcat command {kind!r}")

    def get_scene(self) -> str:
        """The static HTML page (what ``Visualizer.static_html()`` asks its window for)."""
        return self.html()

    def _delete(self, path: str) -> None:
        prefix = path.rstrip("/") + "/"
        for key in [k for k in self._nodes if k == path or k.startswith(prefix) or not path]:
            del self._nodes[key]

    # --------------------------------------------------------------------- inspection
    @property
    def object_paths(self) -> tuple[str, ...]:
        """Paths of the nodes that hold an object, in insertion order."""
        return tuple(p for p, n in self._nodes.items() if n.object is not None)

    def object(self, path: str) -> dict[str, Any]:
        """The lowered ``set_object`` command at ``path`` (KeyError if none)."""
        node = self._nodes.get(path)
        if node is None or node.object is None:
            raise KeyError(f"no object at {path!r}")
        return node.object

    def transform(self, path: str) -> dict[str, Any] | None:
        """The lowered ``set_transform`` command at ``path``, or None."""
        node = self._nodes.get(path)
        return None if node is None else node.transform

    def properties(self, path: str) -> list[dict[str, Any]]:
        """The lowered ``set_property`` commands at ``path`` (after its last object)."""
        node = self._nodes.get(path)
        return [] if node is None else list(node.properties)

    @property
    def animations(self) -> list[dict[str, Any]]:
        """The lowered ``set_animation`` commands, in insertion order."""
        return [n.animation for n in self._nodes.values() if n.animation is not None]

    # -------------------------------------------------------------------------- output
    def commands(self) -> list[dict[str, Any]]:
        """All recorded commands in replay order (per node: object, properties, transform)."""
        out: list[dict[str, Any]] = []
        for node in self._nodes.values():
            if node.object is not None:
                out.append(node.object)
            out.extend(node.properties)
            if node.transform is not None:
                out.append(node.transform)
        out.extend(self.animations)  # last: animated nodes exist by then
        return out

    def encoded_commands(self) -> list[str]:
        """The commands of :meth:`commands`, each msgpack-packed and base64-encoded."""
        import umsgpack

        return [base64.b64encode(umsgpack.packb(c)).decode("ascii") for c in self.commands()]

    def html(self, title: str = "phantom_ctrl replay") -> str:
        """The self-contained HTML page: three.js bundle plus the recorded commands."""
        commands = ",\n".join(f'"{e}"' for e in self.encoded_commands())
        return _PAGE.format(title=_html.escape(title), bundle=meshcat_bundle(), commands=commands)


def meshcat_bundle() -> str:
    """The three.js viewer bundle shipped with meshcat, safe inside a ``<script>`` element."""
    import meshcat

    dist = Path(meshcat.__file__).parent / "viewer" / "dist"  # meshcat's VIEWER_ROOT
    bundle = (dist / "main.min.js").read_text(encoding="utf-8")
    return bundle.replace("</script", "<\\/script")  # nothing in it closes the tag early
