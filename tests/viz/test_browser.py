"""The static HTML replay in a real headless browser: no JavaScript errors, a drawn scene.

Needs Debian's ``chromium`` (``.ci/run`` installs it); without it the test is skipped with
the reason. WebGL runs on SwiftShader (software), so no GPU is needed.
"""

import shutil
import subprocess

import numpy as np
import pytest

from phantom_ctrl.viz.meshcat import write_html

_BROWSERS = ("chromium", "chromium-browser", "google-chrome")
_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--enable-unsafe-swiftshader",
    "--use-angle=swiftshader",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--window-size=800,600",
    "--virtual-time-budget=5000",
    "--enable-logging=stderr",
    "--v=0",
)


def _browser():
    for name in _BROWSERS:
        path = shutil.which(name)
        if path:
            return path
    pytest.skip(
        f"no headless browser found ({', '.join(_BROWSERS)}); "
        "install Debian's chromium: apt-get install -y chromium"
    )


def _screenshot(browser, page, tmp_path):
    png = tmp_path / "shot.png"
    cmd = [
        browser,
        *_FLAGS,
        f"--user-data-dir={tmp_path / 'profile'}",
        f"--screenshot={png}",
        page.as_uri(),
    ]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0 and png.is_file(), result.stderr[-2000:]
    console = [line for line in result.stderr.splitlines() if ":CONSOLE" in line]
    return png, console


def test_static_html_loads_without_errors_and_draws_the_scene(runs, tmp_path):
    from PIL import Image

    browser = _browser()
    log, robot, obstacle = runs["phantom"]
    page = write_html(log, robot, tmp_path / "replay.html", obstacle, downsample=2)
    png, console = _screenshot(browser, page, tmp_path)
    errors = [line for line in console if "Uncaught" in line or "Error:" in line]
    assert not errors, errors
    rgb = np.asarray(Image.open(png).convert("RGB")).astype(int)
    assert len(np.unique(rgb.reshape(-1, 3), axis=0)) > 256  # a rendered, shaded scene
    # The background gradient and grid are blue/grey; the red obstacle slab is drawn by WebGL.
    reddish = (rgb[..., 0] - rgb[..., 2]) > 40
    assert reddish.mean() > 0.01, f"obstacle hardly visible: {reddish.mean():.4f}"


def test_a_javascript_error_is_detected(tmp_path):
    """The console scan above is not vacuous: an uncaught error shows up in it."""
    browser = _browser()
    page = tmp_path / "bad.html"
    page.write_text("<html><body><script>notDefinedAnywhere();</script></body></html>")
    _, console = _screenshot(browser, page, tmp_path)
    assert any("Uncaught ReferenceError" in line for line in console), console


def _arrow_pixels(rgb):
    """Pixels of the purple contact-force arrow (0x9C27B0, shaded)."""
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    return (r > 110) & (b > 130) & (g < 80) & (np.abs(r - b) < 70)


def test_side_by_side_page_shows_the_force_contrast_at_peak_contact(runs, tmp_path):
    """Two panes, same camera and force scale, opened at the peak: the arrow shows in one."""
    from PIL import Image

    from phantom_ctrl.log import RunLog
    from phantom_ctrl.viz.meshcat import Panel, write_comparison

    browser = _browser()
    log, robot, obstacle = runs["phantom"]
    weak = RunLog(np.array(log.t), dict(log.signals, F_contact=np.asarray(log["F_contact"]) / 36),
                  log.metadata)
    k = int(np.linalg.norm(log["F_contact"][:, 0], axis=1).argmax())
    panels = [Panel("strong", log, robot, obstacle), Panel("weak", weak, robot, obstacle)]
    page = write_comparison(panels, tmp_path / "cmp.html", at_time=float(log.t[k]))
    png, console = _screenshot(browser, page, tmp_path)
    errors = [line for line in console if "Uncaught" in line or "Error:" in line]
    assert not errors, errors
    rgb = np.asarray(Image.open(png).convert("RGB")).astype(int)
    left, right = np.array_split(rgb, 2, axis=1)
    for pane in (left, right):  # both panes rendered a shaded scene
        assert len(np.unique(pane.reshape(-1, 3), axis=0)) > 256
    strong, faint = _arrow_pixels(left).sum(), _arrow_pixels(right).sum()
    assert strong > 0.002 * left[..., 0].size and strong > 5 * faint, (strong, faint)
