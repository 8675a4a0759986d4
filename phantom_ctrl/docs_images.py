"""``python -m phantom_ctrl.reproduce --docs-images [DIR]``: every picture of the docs, lossless.

Regenerates every image the documentation shows (``docs/img/``) from real, seeded runs:

* the figures of ``reproduce --quick`` (each says "quick run" under it), copied as written
  (lossless PNG, no quantisation);
* the 3D replays, taken with a headless browser (:mod:`phantom_ctrl.viz.screenshot`): the
  Fig. 7 conditions side by side at the NDOB's peak contact and after playback has ended,
  and a UR5 pressing into a half-space (``configs/ur5_halfspace_quick.yaml``) at its peak,
  the whole arm and the wall in view;
* the real-arm path: a realistic simulated Panda log (``real_like_panda_quick``) learned
  with ``configs/learn_panda.yaml`` and a fifth held out, its ``heldout.png``.

:data:`DOCS_IMAGES` lists every image and what produces it; the test suite checks that it
covers every image the docs and the README reference.
"""

from __future__ import annotations

import os
import re
import shutil
import tempfile
from pathlib import Path

import numpy as np

from phantom_ctrl.errors import PhantomCtrlError
from phantom_ctrl.io.log import RunLog

__all__ = ["DOCS_IMAGES", "REPRODUCED", "SCREENSHOTS", "LEARNED", "generate",
           "referenced_images"]

#: docs/img name → the figure of ``reproduce --quick`` it is (a path in its output).
REPRODUCED = {
    "fig3_observers.png": "fig3/fig3_observers.png",
    "separation.png": "framework/separation.png",
    "fig4_networks.png": "fig4/fig4_networks.png",
    "learning_curve.png": "learning_curve/learning_curve.png",
    "fig5_model_error_figure_eight.png": "fig5_fig6/fig5_model_error_figure_eight.png",
    "fig6_model_error_exciting.png": "fig5_fig6/fig6_model_error_exciting.png",
    "fig7_virtual_fixture.png": "fig7/fig7_virtual_fixture.png",
    "fig7_virtual_fixture_saturated.png": "fig7/fig7_virtual_fixture_saturated.png",
    "hri_setpoint.png": "hri_setpoint/hri_setpoint.png",
    "sensing.png": "sensing/sensing.png",
    "collision_roc.png": "collisions/roc.png",
    "collision_delay.png": "collisions/delay_vs_force.png",
}
#: docs/img name → the replay picture it is.
SCREENSHOTS = {
    "replay_fig7_ndob_fnn.png": "Fig. 7 side by side at the NDOB condition's peak contact",
    "replay_fig7_ended.png": "Fig. 7 side by side after playback has ended",
    "replay_ur5.png": "a UR5 pressing into a half-space at its peak contact, whole arm",
}
#: docs/img name → the learn-from-logs picture it is.
LEARNED = {"heldout_panda.png": "held-out τ̂_ext per stage of a realistic Panda log"}
DOCS_IMAGES = {**{k: f"reproduce --quick: {v}" for k, v in REPRODUCED.items()},
               **SCREENSHOTS, **LEARNED}
_WINDOW = (1000, 700)  # [px] the replay pictures' browser window


def referenced_images(root: str | Path = ".") -> set[str]:
    """Names of the ``img/*.png`` images the docs pages and the README show."""
    root = Path(root)
    pages = [root / "README.md", *sorted((root / "docs").rglob("*.md"))]
    found: set[str] = set()
    for page in pages:
        found.update(re.findall(r"\]\((?:\.\./)*(?:docs/)?img/([\w.-]+\.png)\)",
                                page.read_text(encoding="utf-8")))
    return found


def _peak_time(log: RunLog) -> float:
    """Time [s] of the largest |F_contact| of run 0."""
    F = np.linalg.norm(np.asarray(log["F_contact"])[:, 0], axis=1)
    return float(log.t[int(F.argmax())])


def _shot(page: Path, png: Path, fragment: str = "", ended: bool = False) -> None:
    from phantom_ctrl.viz.screenshot import screenshot

    budget = 5000
    for _ in range(4):  # after playback: until the page says it has ended
        shot = screenshot(page, png, _WINDOW, fragment, budget)
        errors = [c for c in shot.console if "Uncaught" in c or "Error:" in c]
        if errors:
            raise PhantomCtrlError(f"{page.name}: {errors[0]}")
        if not ended or 'data-state="ended"' in shot.dom:
            return
        budget *= 2
    raise PhantomCtrlError(f"{page.name}: playback did not end within {budget} ms")


def _replays(rep: Path, work: Path, out: Path) -> None:
    """The three replay pictures, from the quick run's Fig. 7 logs and a UR5 run."""
    from phantom_ctrl.commands.sim import main as sim
    from phantom_ctrl.commands.viz import main as viz
    from phantom_ctrl.io.log import read_log

    logs = [str(rep / "fig7" / f"condition_{c}.parquet") for c in ("ndob", "fnn")]
    page = work / "fig7.html"
    if viz(["--log", logs[0], "--log", logs[1], "--html", str(page), "--frame", "motion"]):
        raise PhantomCtrlError("the Fig. 7 replay page failed")
    peak = _peak_time(read_log(logs[0]))
    _shot(page, out / "replay_fig7_ndob_fnn.png", f"#t={peak:.2f}")
    _shot(page, out / "replay_fig7_ended.png", ended=True)
    ur5 = work / "ur5"
    if sim(["--config", "ur5_halfspace_quick", "--out", str(ur5), "--quiet"]):
        raise PhantomCtrlError("the UR5 half-space run failed")
    if viz(["--log", str(ur5 / "log.parquet"), "--html", str(work / "ur5.html")]):
        raise PhantomCtrlError("the UR5 replay page failed")
    peak = _peak_time(read_log(ur5 / "log.parquet"))
    _shot(work / "ur5.html", out / "replay_ur5.png", f"#t={peak:.2f}")


def _learned(work: Path, out: Path) -> None:
    """The real-arm path's picture: learn on a realistic Panda log, a fifth held out."""
    from phantom_ctrl.commands.sim import main as sim
    from phantom_ctrl.learn.pipeline import learn_from_logs
    from phantom_ctrl.resources import package_file
    from phantom_ctrl.sim.config import read_yaml

    log = work / "real_like_panda"
    if sim(["--config", "real_like_panda_quick", "--out", str(log), "--quiet"]):
        raise PhantomCtrlError("the realistic Panda log failed")
    cfg = dict(read_yaml(package_file("configs") / "learn_panda.yaml"), holdout=0.2)
    learn_from_logs(cfg, [log / "real_like_panda.csv"], out=work / "learn_panda")
    shutil.copyfile(work / "learn_panda" / "heldout.png", out / "heldout_panda.png")


def generate(out: str | Path = "docs/img", progress: bool = False) -> list[Path]:
    """Regenerate every image of :data:`DOCS_IMAGES` into ``out`` (replacing them).

    Nothing in ``out`` changes unless every image was made.

    Raises:
        PhantomCtrlError: Without a headless browser, or if a run or a picture fails.
    """
    from phantom_ctrl.reproduce import reproduce
    from phantom_ctrl.viz.screenshot import BROWSERS, find_browser

    if find_browser() is None:
        raise PhantomCtrlError(f"the replay pictures need a headless browser ({BROWSERS[0]})")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="phantom_ctrl-docs-") as tmp:
        work, staged = Path(tmp), Path(tmp) / "img"
        staged.mkdir()
        rep = work / "reproduce"
        reproduce(rep, quick=True, progress=progress)
        for name, src in REPRODUCED.items():
            shutil.copyfile(rep / src, staged / name)
        _replays(rep, work, staged)
        _learned(work, staged)
        missing = sorted(set(DOCS_IMAGES) - {p.name for p in staged.iterdir()})
        if missing:
            raise PhantomCtrlError(f"images not made: {', '.join(missing)}")
        for name in DOCS_IMAGES:
            os.replace(shutil.copyfile(staged / name, out / f".{name}.tmp"), out / name)
    return [out / name for name in DOCS_IMAGES]
