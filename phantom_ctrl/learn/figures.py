"""The learn folder's picture: the held-out τ̂_ext per joint, stage by stage, on one axis.

In free motion the external torque is zero, so every line's distance from zero is the error of
that stage: the observer alone (on the URDF model), the observer on the identified model, and
that minus the network. All stages of a joint share one axis, so how much each stage removes
reads directly; the network's ±2σ band is drawn around the last stage (within the lines'
range). Colours are the project palette's (:mod:`phantom_ctrl.viz.palette`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["heldout_figure", "plot_heldout", "STAGE_LABELS"]

#: How each stage is named in the legend.
STAGE_LABELS = {"urdf": "observer alone (URDF model)", "identified": "identified model",
                "identified+network": "identified + network", "urdf+network": "URDF + network"}
_SHORT = {"urdf": "observer alone", "identified": "identified",
          "identified+network": "+ network", "urdf+network": "+ network"}


def _stage_style(name: str) -> dict[str, Any]:
    from phantom_ctrl.viz.palette import color

    width = {"urdf": 0.9, "identified": 1.6}.get(name, 0.8)  # the network's line on top
    return {"color": color(name), "lw": width, "label": STAGE_LABELS.get(name, name)}


def plot_heldout(t: np.ndarray, res: dict[str, np.ndarray], rms: dict[str, list[float]],
                 joint_names: list[str] | None = None) -> Any:
    """The figure: per joint one axis, every stage's τ̂_ext [N·m] against time [s].

    Args:
        t: Time of each held-out sample, (N,) [s].
        res: Per stage (and ``std``, the network's predictive std) arrays (N, n) [N·m].
        rms: Per stage, the RMS per joint [N·m] (written in each joint's title).
        joint_names: Titles of the joints (default j1, j2, ...).
    """
    from phantom_ctrl.viz.palette import color
    from phantom_ctrl.viz.plots import pyplot

    plt = pyplot()
    stages = [k for k in res if k != "std"]
    n = res[stages[0]].shape[1]
    names = joint_names or [f"j{i + 1}" for i in range(n)]
    fig, axes = plt.subplots(n, 1, figsize=(8.0, 1.35 * n + 1.0), sharex=True, squeeze=False)
    for i, ax in enumerate(axes[:, 0]):
        for name in stages:
            ax.plot(t, res[name][:, i], **_stage_style(name))
        lo, hi = ax.get_ylim()
        if "std" in res:
            last, band = res[stages[-1]][:, i], 2.0 * res["std"][:, i]
            ax.fill_between(t, last - band, last + band, lw=0, alpha=0.2,
                            color=color(stages[-1]), label="±2σ of the network")
            ax.set_ylim(lo, hi)  # the lines set the range, not a wide band
        ax.axhline(0.0, color=color("truth"), lw=0.5)
        values = ", ".join(f"{_SHORT.get(k, k)} {rms[k][i]:.3g}" for k in stages if k in rms)
        ax.set_title(f"{names[i]} RMS [N·m]: {values}", fontsize=7, loc="left", pad=2)
        ax.set_ylabel(f"{names[i]} [N·m]", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    top = 1.0 - 0.55 / fig.get_figheight()  # [figure fraction] under the title and legend
    fig.suptitle("held-out τ̂_ext in free motion (the true value is 0), every stage on one "
                 "axis per joint", fontsize=9, y=0.995)
    fig.legend(handles, labels, loc="upper center", ncol=len(labels), fontsize=8,
               frameon=False, bbox_to_anchor=(0.5, 1.0 - 0.3 / fig.get_figheight()))
    axes[-1, 0].set_xlabel("t [s] (held-out samples)", fontsize=8)
    fig.tight_layout(rect=(0, 0, 1, top))
    return fig


def heldout_figure(result: Any, path: str | Path) -> Path:
    """Write the held-out τ̂_ext [N·m] of every stage per joint against time [s] as PNG.

    Args:
        result: A :class:`~phantom_ctrl.learn.pipeline.LearnResult` with held-out segments.
        path: The PNG to write.
    """
    from phantom_ctrl.learn.pipeline import _residuals
    from phantom_ctrl.viz.plots import save_figure

    rows = [r for r in result.segments if r.part != "train"]
    res = _residuals(rows, result.observer, result.model, 0.0)
    t = np.concatenate([r.segment.t for r in rows])
    ev = result.metrics["evaluation"]["held_out"]["stages"]
    fig = plot_heldout(t, res, {k: v["rms_Nm"] for k, v in ev.items()})
    path = Path(path)
    save_figure(fig, path, dpi=110)
    return path
