"""Pictures of a replay page from a headless Chromium (software WebGL, no GPU needed).

The page is self-contained, so a ``file://`` URL is enough. ``--virtual-time-budget`` lets the
page run that long in virtual time before the picture is taken; the same run dumps the page's
DOM, so what the overlays and the player show (``data-state="ended"`` once playback has
ended) is read beside the picture.
"""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

from phantom_ctrl.errors import PhantomCtrlError

__all__ = ["BROWSERS", "Shot", "find_browser", "screenshot"]

BROWSERS = ("chromium", "chromium-browser", "google-chrome")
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
    "--hide-scrollbars",
    "--enable-logging=stderr",
    "--v=0",
)


def find_browser() -> str | None:
    """Path of the first headless-capable browser on PATH, or None."""
    for name in BROWSERS:
        path = shutil.which(name)
        if path:
            return path
    return None


@dataclass(frozen=True)
class Shot:
    """A picture of a page and what the page held when it was taken.

    Attributes:
        png: The picture.
        dom: The page's HTML after the budget (its overlays' text, ``data-state``).
        console: The page's console lines (JavaScript errors show there).
    """

    png: Path
    dom: str
    console: list[str]


def _run(args: list[str], page: Path, fragment: str, budget_ms: int,
         size: tuple[int, int]) -> subprocess.CompletedProcess:
    browser = find_browser()
    if browser is None:
        raise PhantomCtrlError(f"no headless browser found ({', '.join(BROWSERS)})")
    with tempfile.TemporaryDirectory(prefix="phantom_ctrl-browser-") as profile:
        cmd = [browser, *_FLAGS, f"--user-data-dir={profile}",
               f"--window-size={size[0]},{size[1]}", f"--virtual-time-budget={budget_ms}",
               *args, Path(page).resolve().as_uri() + fragment]
        result = subprocess.run(cmd, capture_output=True, text=True, timeout=180)
    if result.returncode != 0:
        raise PhantomCtrlError(f"the browser failed on {page}: {result.stderr[-500:]}")
    return result


def screenshot(page: str | Path, png: str | Path, size: tuple[int, int] = (1000, 700),
               fragment: str = "", budget_ms: int = 5000) -> Shot:
    """Take a PNG of ``page`` (``fragment``: e.g. ``"#t=1.51"``) after ``budget_ms``.

    Raises:
        PhantomCtrlError: Without a browser, or if it fails or writes no picture.
    """
    png = Path(png).resolve()
    result = _run([f"--screenshot={png}", "--dump-dom"], Path(page), fragment, budget_ms, size)
    if not png.is_file():
        raise PhantomCtrlError(f"the browser wrote no picture of {page}")
    console = [line for line in result.stderr.splitlines() if ":CONSOLE" in line]
    return Shot(png, result.stdout, console)
