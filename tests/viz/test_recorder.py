"""SceneRecorder keeps the scene the way meshcat's server does and renders it offline."""

import base64
import re
from pathlib import Path

import meshcat
import meshcat.geometry as mg
import numpy as np
import umsgpack
from meshcat.animation import Animation

from phantom_ctrl.viz.recorder import SceneRecorder


def _decoded_commands(page):
    encoded = re.findall(r'^"([A-Za-z0-9+/=]+)"', page, re.M)
    return [umsgpack.unpackb(base64.b64decode(c)) for c in encoded]


def test_object_replaces_properties_and_delete_removes_subtree():
    rec = SceneRecorder()
    vis = rec.visualizer()
    vis["a/b"].set_object(mg.Box([1, 1, 1]))
    vis["a/b"].set_property("visible", False)
    vis["a/b"].set_object(mg.Sphere(1.0))  # a new object drops the old properties
    vis["a/c"].set_object(mg.Box([1, 2, 3]))
    vis["a/c"].set_transform(np.eye(4))
    assert rec.object_paths == ("/meshcat/a/b", "/meshcat/a/c")
    assert [c["type"] for c in rec.commands()] == ["set_object", "set_object", "set_transform"]
    vis["a"].delete()
    assert rec.object_paths == ()


def test_html_replays_every_command_in_order_after_the_bundle():
    rec = SceneRecorder()
    vis = rec.visualizer()
    vis["box"].set_object(mg.Box([0.1, 0.2, 0.3]))
    anim = Animation()
    with anim.at_frame(vis, 0) as frame:
        frame["box"].set_transform(np.eye(4))
    vis.set_animation(anim)
    vis["box"].set_transform(np.diag([1.0, 1.0, 1.0, 1.0]))
    page = vis.static_html()  # goes through the window, no server
    assert page == rec.html()
    decoded = _decoded_commands(page)
    assert [c["type"] for c in decoded] == ["set_object", "set_transform", "set_animation"]
    assert decoded == rec.commands()
    bundle = (Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js").read_text()
    assert 0 <= page.find(bundle) < page.index("new MeshCat.Viewer(")  # inlined, before use
