"""The static HTML page of one or more replays side by side, each with its overlay.

Each pane is a Meshcat viewer fed with a :class:`~phantom_ctrl.viz.recorder.SceneRecorder`'s
commands, and an overlay with the pane's label, the animation time, |F_contact| at that time,
the force-arrow scale, the colour legend and, beside the end effector, the force's value. One
player under the panes (play / pause, a time slider, loop) owns the clock and sets every
pane to the same time, so two runs are compared frame by frame; the first pane's camera
drives the others. Played to the end, the page stops on the last frame, the overlays and
every pane showing it (or starts again with loop on). A pane narrower than tall moves its
camera back so that the framing (made for the height) holds. The page URL may carry
``#t=<seconds>`` to open paused at that time (``at_time`` does the same).
"""

from __future__ import annotations

import html as _html
import json
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["Pane", "page_html", "PLAYER_HEIGHT_PX"]

PLAYER_HEIGHT_PX = 30

_STYLE = """body { margin: 0; font-family: sans-serif; }
#panes { display: flex; width: 100vw; height: calc(100vh - %(h)dpx); }
.pane { position: relative; flex: 1; height: 100%%; overflow: hidden; border-left: 2px solid #fff; }
.view { width: 100%%; height: 100%%; }
.overlay, .legend { position: absolute; left: 8px; padding: 5px 8px; border-radius: 4px;
  background: rgba(255, 255, 255, 0.85); font-size: 13px; line-height: 1.45; pointer-events: none; }
.overlay { top: 8px; }
.legend { bottom: 8px; font-size: 12px; }
.overlay .label { font-weight: bold; font-size: 14px; }
.legend .sw { display: inline-block; width: 18px; height: 4px; margin-right: 5px;
  vertical-align: middle; }
.legend .dot { display: inline-block; width: 9px; height: 9px; border-radius: 50%%;
  margin: 0 4px 0 2px; vertical-align: middle; }
.flabel { position: absolute; display: none; padding: 0 3px; border-radius: 3px;
  font-size: 12px; font-weight: bold; background: rgba(255, 255, 255, 0.8);
  pointer-events: none; white-space: nowrap; }
#player { display: flex; align-items: center; gap: 10px; height: %(h)dpx; padding: 0 10px;
  box-sizing: border-box; background: #f2f2f2; font-size: 13px; }
#player input[type=range] { flex: 1; }
#player button { width: 34px; }
"""

_SCRIPT = """
var panes = {panes};
var hash = /[#&]t=([0-9.eE+-]+)/.exec(window.location.hash);
var atTime = hash ? parseFloat(hash[1]) : {at_time};
var t0 = panes[0].t0;
var duration = Math.max.apply(null, panes.map(function (p) {{ return p.t[p.t.length - 1] - t0; }}));
var clock = {{t: atTime !== null ? Math.max(0, Math.min(duration, atTime - t0)) : 0,
  playing: atTime === null, last: null, shown: -1}};
var loopBox = document.getElementById("loop");
loopBox.checked = {loop};
var viewers = panes.map(function (pane, i) {{
  var el = document.getElementById("view" + i);
  var v = new MeshCat.Viewer(el);
  pane.commands.forEach(function (c) {{
    var raw = atob(c), bytes = new Uint8Array(raw.length);
    for (var j = 0; j < raw.length; j++) {{ bytes[j] = raw.charCodeAt(j); }}
    v.handle_command_bytearray(bytes);
  }});
  var aspect = el.clientWidth / el.clientHeight;
  if (aspect < 1) {{ v.camera.position.multiplyScalar(1 / aspect); }}  // framed for width too
  v.animator.pause();  // the page's player owns the clock
  var row = v.animator.folder.domElement.parentNode;
  if (row) {{ row.style.display = "none"; }}  // its play / pause would fight the player
  var g = v.gui.domElement;
  if (i > 0) {{ g.style.display = "none"; }} else {{
    // closed, narrow, bottom right: off the titles (top) and the legend (bottom left); its
    // button hangs under the panel, so the panel ends one button height above the bottom
    v.gui.close(); v.gui.width = 160; g.style.top = "auto"; g.style.bottom = "20px";
  }}
  return v;
}});
var slider = document.getElementById("slider"), button = document.getElementById("play");
slider.max = duration;
slider.step = panes[0].t.length > 1 ? (panes[0].t[1] - panes[0].t[0]) : 0.01;
function index(t, ts) {{
  var lo = 0, hi = ts.length - 1;
  while (lo < hi) {{ var m = (lo + hi + 1) >> 1; if (ts[m] <= t + 1e-9) lo = m; else hi = m - 1; }}
  return lo;
}}
function nowOf(v) {{ return v.animator.actions.length ? v.animator.actions[0].time : 0; }}
function place(i, k) {{
  var p = panes[i], v = viewers[i], el = document.getElementById("flabel" + i);
  var node = v.scene_tree.find(["meshcat", "contact_force"]).object;
  if (!(p.force[k] > 0) || !node) {{ el.style.display = "none"; return; }}
  v.scene.updateMatrixWorld(true);
  v.camera.updateMatrixWorld(true);
  var at = v.camera.position.clone().set(0, p.at[k], 0);
  node.localToWorld(at);
  at.project(v.camera);
  var box = document.getElementById("view" + i);
  el.style.left = ((at.x + 1) / 2 * box.clientWidth + 6) + "px";
  el.style.top = ((1 - at.y) / 2 * box.clientHeight - 8) + "px";
  el.textContent = p.force[k].toFixed(p.digits) + " N";
  el.style.display = "block";
}}
function show(t) {{
  viewers.forEach(function (v, i) {{
    if (Math.abs(nowOf(v) - t) > 1e-9 || clock.shown !== t) {{ v.animator.seek(t); }}
    if (i > 0) {{
      v.camera.position.copy(viewers[0].camera.position);
      v.camera.quaternion.copy(viewers[0].camera.quaternion);
      v.set_dirty();
    }}
    var p = panes[i], k = index(t + t0, p.t);
    document.getElementById("time" + i).textContent = p.t[k].toFixed(2);
    document.getElementById("force" + i).textContent = p.force[k].toFixed(p.digits);
    document.getElementById("pane" + i).setAttribute("data-t", nowOf(v).toFixed(6));
    place(i, k);
  }});
  clock.shown = t;
  slider.value = t;
  button.textContent = clock.playing ? "\\u275a\\u275a" : "\\u25b6";
  document.getElementById("clock").textContent =
    "t = " + (t + t0).toFixed(2) + " / " + (duration + t0).toFixed(2) + " s";
  document.body.setAttribute("data-state", clock.playing ? "playing" :
    (t >= duration ? "ended" : "paused"));
}}
button.onclick = function () {{
  if (!clock.playing && clock.t >= duration) {{ clock.t = 0; }}
  clock.playing = !clock.playing;
  clock.last = null;
}};
slider.oninput = function () {{ clock.playing = false; clock.t = parseFloat(slider.value); }};
function tick(now) {{
  if (clock.playing) {{
    if (clock.last !== null) {{ clock.t += (now - clock.last) / 1000; }}
    clock.last = now;
    if (clock.t >= duration) {{
      if (loopBox.checked && duration > 0) {{ clock.t = clock.t % duration; }}
      else {{ clock.t = duration; clock.playing = false; clock.last = null; }}
    }}
  }}
  show(clock.t);
  requestAnimationFrame(tick);
}}
show(clock.t);
requestAnimationFrame(tick);
"""


@dataclass(frozen=True)
class Pane:
    """One viewer of the page.

    Attributes:
        commands: The viewer's recorded Meshcat commands, base64 msgpack.
        label: Title of the pane.
        t: Time of each animation frame [s] (frame k plays at ``t[k] - t[0]``).
        force_N: |F_contact| at each frame [N] (zeros if the log has none).
        force_scale: Arrow length per newton [m/N].
        label_at: Where each frame's force value is written, along the arrow from its
            base [m] (the arrow's tip, or the small-force marker); None: at the base.
    """

    commands: list[str]
    label: str
    t: np.ndarray
    force_N: np.ndarray
    force_scale: float
    label_at: np.ndarray | None = None


def _legend() -> str:
    from phantom_ctrl.viz.scene import COLORS

    def sw(key: str) -> str:
        return f'<span class="sw" style="background:#{COLORS[key]:06x}"></span>'

    def dot(key: str, translucent: bool = False) -> str:
        alpha = "80" if translucent else ""
        return f'<span class="dot" style="background:#{COLORS[key]:06x}{alpha}"></span>'

    return "<br>".join([
        f"{sw('actual')}end-effector path {dot('actual', True)}end effector",
        f"{sw('desired')}desired path {dot('desired')}desired point",
        f"{sw('obstacle')}obstacle (virtual fixture)",
        f"{sw('force')}contact force on the robot {dot('force')}below the arrow scale",
    ])


def _overlay(i: int, pane: Pane) -> str:
    scale = pane.force_scale * 1e3  # [mm/N]
    return (
        f'<div class="overlay"><div class="label">{_html.escape(pane.label)}</div>'
        f't = <span id="time{i}">0.00</span> s &nbsp; '
        f'|F<sub>contact</sub>| = <span id="force{i}">0</span> N<br>'
        f"force arrow: {scale:.3g} mm/N (peak {pane.force_N.max(initial=0.0):.3g} N)</div>"
        f'<div class="legend">{_legend()}</div><div class="flabel" id="flabel{i}"></div>'
    )


_PLAYER = ('<div id="player"><button id="play" title="play / pause">&#9654;</button>'
           '<input type="range" id="slider" min="0" value="0">'
           '<span id="clock"></span><label><input type="checkbox" id="loop"> loop</label></div>')


def page_html(panes: Sequence[Pane], title: str, at_time: float | None = None,
              loop: bool = False) -> str:
    """The self-contained page (three.js bundle inside; nothing fetched) of the panes.

    Args:
        panes: The viewers, left to right.
        title: The page's title.
        at_time: Open paused at this log time [s] (None: play from the start).
        loop: Start with the player's loop on (default: stop on the last frame).
    """
    from phantom_ctrl.viz.recorder import meshcat_bundle

    data = [
        {"commands": p.commands, "t": np.round(p.t, 6).tolist(), "t0": float(p.t[0]),
         "force": np.round(p.force_N, 6).tolist(),
         "at": np.round(np.zeros_like(p.t) if p.label_at is None else p.label_at, 7).tolist(),
         "digits": 3 if p.force_N.max(initial=0.0) < 10 else 1}
        for p in panes
    ]
    body = "".join(
        f'<div class="pane" id="pane{i}"><div class="view" id="view{i}"></div>'
        f"{_overlay(i, p)}</div>"
        for i, p in enumerate(panes)
    )
    script = _SCRIPT.format(panes=json.dumps(data),
                            at_time="null" if at_time is None else repr(float(at_time)),
                            loop="true" if loop else "false")
    style = _STYLE % {"h": PLAYER_HEIGHT_PX}
    return (
        f'<!DOCTYPE html>\n<html>\n<head><meta charset="utf-8"><title>{_html.escape(title)}'
        f"</title>\n<style>{style}</style></head>\n<body>\n<div id=\"panes\">{body}</div>\n"
        f"{_PLAYER}\n<script>\n{meshcat_bundle()}\n</script>\n<script>{script}</script>\n"
        "</body>\n</html>\n"
    )
