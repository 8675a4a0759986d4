"""The static HTML replay in a real headless browser: no JavaScript errors, a drawn scene.

Needs Debian's ``chromium`` (``.ci/run`` installs it); without it the test is skipped with
the reason. WebGL runs on SwiftShader (software), so no GPU is needed. Each test is one
browser run: the picture and the page's DOM come from the same run.
"""

import re

import numpy as np
import pytest

from phantom_ctrl.io.log import RunLog
from phantom_ctrl.viz.meshcat import Panel, write_comparison
from phantom_ctrl.viz.screenshot import BROWSERS, find_browser, screenshot


@pytest.fixture(scope="module")
def browser():
    if find_browser() is None:
        pytest.skip(f"no headless browser found ({', '.join(BROWSERS)}); "
                    "install Debian's chromium: apt-get install -y chromium")


def _errors(shot):
    return [line for line in shot.console if "Uncaught" in line or "Error:" in line]


def _rgb(png):
    from PIL import Image

    return np.asarray(Image.open(png).convert("RGB")).astype(int)


def _weak(log, factor=36.0):
    return RunLog(np.array(log.t), dict(log.signals,
                                        F_contact=np.asarray(log["F_contact"]) / factor),
                  log.metadata)


def test_played_to_the_end_both_panes_and_overlays_show_the_last_frame(runs, tmp_path, browser):
    """Left to play, the page stops on its last frame: the player, both overlays (time and
    |F|) and both viewers' animation time agree; the scene is drawn, the obstacle shows."""
    log, robot, obstacle = runs["phantom"]
    panels = [Panel("strong", log, robot, obstacle), Panel("weak", _weak(log), robot, obstacle)]
    page = write_comparison(panels, tmp_path / "cmp.html", downsample=2, frame="motion")
    shot = screenshot(page, tmp_path / "end.png", (800, 600), budget_ms=4000)
    assert not _errors(shot), _errors(shot)
    dom = shot.dom
    assert 'data-state="ended"' in dom
    t_last = float(log.t[::2][-1])
    assert re.findall(r'id="time\d">([^<]*)<', dom) == [f"{t_last:.2f}"] * 2
    duration = t_last - float(log.t[0])
    assert [float(v) for v in re.findall(r'data-t="([^"]*)"', dom)] == \
        pytest.approx([duration] * 2, abs=1e-6)  # the scenes, not only the overlays
    F_last = np.linalg.norm(log["F_contact"][::2][-1, 0])
    forces = re.findall(r'id="force\d">([^<]*)<', dom)
    assert forces[0] == f"{F_last:.3f}"
    rgb = _rgb(shot.png)
    assert len(np.unique(rgb.reshape(-1, 3), axis=0)) > 256  # a rendered, shaded scene
    reddish = (rgb[..., 0] - rgb[..., 2]) > 40  # the red obstacle slab, drawn by WebGL
    assert reddish.mean() > 0.01, f"obstacle hardly visible: {reddish.mean():.4f}"


def test_a_javascript_error_is_detected(tmp_path, browser):
    """The console scan above is not vacuous: an uncaught error shows up in it."""
    page = tmp_path / "bad.html"
    page.write_text("<html><body><script>notDefinedAnywhere();</script></body></html>")
    shot = screenshot(page, tmp_path / "bad.png", (200, 200), budget_ms=500)
    assert any("Uncaught ReferenceError" in line for line in shot.console), shot.console


def _arrow_pixels(rgb):
    """Pixels of the purple contact-force arrow (0x9C27B0, shaded)."""
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    return (r > 110) & (b > 130) & (g < 80) & (np.abs(r - b) < 70)


def test_side_by_side_page_shows_the_force_contrast_at_peak_contact(runs, tmp_path, browser):
    """Two panes, same camera and force scale, opened at the peak: the arrow shows in one,
    the weak force's value is written beside the end effector in the other."""
    log, robot, obstacle = runs["phantom"]
    k = int(np.linalg.norm(log["F_contact"][:, 0], axis=1).argmax())
    panels = [Panel("strong", log, robot, obstacle), Panel("weak", _weak(log), robot, obstacle)]
    page = write_comparison(panels, tmp_path / "cmp.html", at_time=float(log.t[k]),
                            frame="motion")
    shot = screenshot(page, tmp_path / "peak.png", (800, 600))
    assert not _errors(shot), _errors(shot)
    rgb = _rgb(shot.png)
    left, right = np.array_split(rgb, 2, axis=1)
    for pane in (left, right):  # both panes rendered a shaded scene
        assert len(np.unique(pane.reshape(-1, 3), axis=0)) > 256
    scene = slice(0, int(0.75 * rgb.shape[0]))  # above the legends (purple swatches)
    strong, faint = _arrow_pixels(left[scene]).sum(), _arrow_pixels(right[scene]).sum()
    assert strong > 0.001 * left[..., 0].size and strong > 5 * faint, (strong, faint)
    weak = np.linalg.norm(log["F_contact"][k, 0]) / 36
    label = re.search(r'id="flabel1"[^>]*style="([^"]*)"[^>]*>([^<]*)<', shot.dom)
    assert label and "display: block" in label.group(1) and label.group(2) == f"{weak:.3f} N"
