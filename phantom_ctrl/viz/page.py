"""The static HTML page of one or more replays side by side, each with its overlay.

Each pane is a Meshcat viewer fed with a :class:`~phantom_ctrl.viz.recorder.SceneRecorder`'s
commands, and an overlay with the pane's label, the animation time, |F_contact| at that time,
the force-arrow scale and the colour legend. The first pane's controls drive every pane (time
and camera), so two runs are compared frame by frame from the same viewpoint; a pane narrower
than tall moves its camera back so that the framing (made for the height) holds. The page
URL may carry ``#t=<seconds>`` to open paused at that time (``at_time`` does the same).
"""

from __future__ import annotations

import html as _html
import json
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["Pane", "page_html"]

_STYLE = """body { margin: 0; font-family: sans-serif; }
#panes { display: flex; width: 100vw; height: 100vh; }
.pane { position: relative; flex: 1; height: 100%; overflow: hidden; border-left: 2px solid #fff; }
.view { width: 100%; height: 100%; }
.overlay, .legend { position: absolute; left: 8px; padding: 5px 8px; border-radius: 4px;
  background: rgba(255, 255, 255, 0.85); font-size: 13px; line-height: 1.45; pointer-events: none; }
.overlay { top: 8px; }
.legend { bottom: 8px; font-size: 12px; }
.overlay .label { font-weight: bold; font-size: 14px; }
.legend .sw { display: inline-block; width: 18px; height: 4px; margin-right: 5px;
  vertical-align: middle; }
"""

_SCRIPT = """
var panes = {panes};
var hash = /[#&]t=([0-9.eE+-]+)/.exec(window.location.hash);
var atTime = hash ? parseFloat(hash[1]) : {at_time};
var viewers = panes.map(function (pane, i) {{
  var v = new MeshCat.Viewer(document.getElementById("view" + i));
  pane.commands.forEach(function (c) {{
    var raw = atob(c), bytes = new Uint8Array(raw.length);
    for (var j = 0; j < raw.length; j++) {{ bytes[j] = raw.charCodeAt(j); }}
    v.handle_command_bytearray(bytes);
  }});
  var el = document.getElementById("view" + i), aspect = el.clientWidth / el.clientHeight;
  if (aspect < 1) {{ v.camera.position.multiplyScalar(1 / aspect); }}  // framed for width too
  if (i > 0 || atTime !== null) {{ v.animator.pause(); }}
  if (i > 0) {{ v.gui.domElement.style.display = "none"; }} else {{ v.gui.close(); }}
  return v;
}});
if (atTime !== null) {{
  viewers.forEach(function (v) {{ v.animator.seek(atTime - panes[0].t0); }});
}}
function nowOf(v) {{ return v.animator.actions.length ? v.animator.actions[0].time : 0; }}
function index(t, ts) {{
  var lo = 0, hi = ts.length - 1;
  while (lo < hi) {{ var m = (lo + hi + 1) >> 1; if (ts[m] <= t + 1e-9) lo = m; else hi = m - 1; }}
  return lo;
}}
function tick() {{
  var t = nowOf(viewers[0]);
  viewers.forEach(function (v, i) {{
    if (i > 0) {{
      if (Math.abs(nowOf(v) - t) > 1e-6) {{ v.animator.seek(t); }}
      v.camera.position.copy(viewers[0].camera.position);
      v.camera.quaternion.copy(viewers[0].camera.quaternion);
      v.set_dirty();
    }}
    var p = panes[i], k = index(t + p.t0, p.t);
    document.getElementById("time" + i).textContent = p.t[k].toFixed(2);
    document.getElementById("force" + i).textContent = p.force[k].toFixed(p.digits);
  }});
  requestAnimationFrame(tick);
}}
tick();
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
    """

    commands: list[str]
    label: str
    t: np.ndarray
    force_N: np.ndarray
    force_scale: float


def _legend() -> str:
    from phantom_ctrl.viz.scene import COLORS

    items = [("actual", "end-effector path"), ("desired", "desired path · ● desired point"),
             ("obstacle", "obstacle (virtual fixture)"), ("force", "contact force on the robot")]
    return "<br>".join(
        f'<span class="sw" style="background:#{COLORS[k]:06x}"></span>{text}' for k, text in items
    )


def _overlay(i: int, pane: Pane) -> str:
    scale = pane.force_scale * 1e3  # [mm/N]
    return (
        f'<div class="overlay"><div class="label">{_html.escape(pane.label)}</div>'
        f't = <span id="time{i}">0.00</span> s &nbsp; '
        f'|F<sub>contact</sub>| = <span id="force{i}">0</span> N<br>'
        f"force arrow: {scale:.3g} mm/N (peak {pane.force_N.max(initial=0.0):.3g} N)</div>"
        f'<div class="legend">{_legend()}</div>'
    )


def page_html(panes: Sequence[Pane], title: str, at_time: float | None = None) -> str:
    """The self-contained page (three.js bundle inside; nothing fetched) of the panes."""
    from phantom_ctrl.viz.recorder import meshcat_bundle

    data = [
        {"commands": p.commands, "t": np.round(p.t, 6).tolist(), "t0": float(p.t[0]),
         "force": np.round(p.force_N, 6).tolist(),
         "digits": 3 if p.force_N.max(initial=0.0) < 10 else 1}
        for p in panes
    ]
    body = "".join(
        f'<div class="pane"><div class="view" id="view{i}"></div>{_overlay(i, p)}</div>'
        for i, p in enumerate(panes)
    )
    script = _SCRIPT.format(panes=json.dumps(data),
                            at_time="null" if at_time is None else repr(float(at_time)))
    return (
        f'<!DOCTYPE html>\n<html>\n<head><meta charset="utf-8"><title>{_html.escape(title)}'
        f"</title>\n<style>{_STYLE}</style></head>\n<body>\n<div id=\"panes\">{body}</div>\n"
        f"<script>\n{meshcat_bundle()}\n</script>\n<script>{script}</script>\n</body>\n</html>\n"
    )
