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
