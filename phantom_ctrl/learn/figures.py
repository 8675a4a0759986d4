"""The learn folder's picture: the held-out τ̂_ext per joint, stage by stage.

In free motion the external torque is zero, so every line's distance from zero is the error of
that stage (the observer on the URDF model, on the identified model, minus the network); the
network's ±2σ band is drawn around the last stage.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["heldout_figure", "STAGE_COLORS"]

#: One colour per stage, the same in every learn figure.
STAGE_COLORS = {"urdf": "0.55", "identified": "tab:blue", "identified+network": "tab:green",
                "urdf+network": "tab:orange"}


def heldout_figure(result: Any, path: str | Path) -> Path:
    """Write the held-out τ̂_ext [N·m] of every stage per joint against time [s] as PNG.

    Args:
        result: A :class:`~phantom_ctrl.learn.pipeline.LearnResult` with held-out segments.
        path: The PNG to write.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from phantom_ctrl.learn.pipeline import _residuals

    rows = [r for r in result.segments if r.part != "train"]
    res = _residuals(rows, result.observer, result.model, 0.0)
    t = np.concatenate([r.segment.t for r in rows])
    stages = [k for k in res if k != "std"]
    n = res[stages[0]].shape[1]
    ev = result.metrics["evaluation"]["held_out"]["stages"]
    fig, axes = plt.subplots(n, 1, figsize=(8.0, 1.3 * n + 1.0), sharex=True, squeeze=False)
    for i, ax in enumerate(axes[:, 0]):
        if "std" in res:
            last = res[stages[-1]][:, i]
            band = 2.0 * res["std"][:, i]
            ax.fill_between(t, last - band, last + band, color=STAGE_COLORS.get(
                stages[-1], "tab:green"), alpha=0.15, lw=0, label="±2σ (network)")
        for name in stages:
            rms = ev[name]["rms_Nm"][i]
            ax.plot(t, res[name][:, i], lw=0.7, color=STAGE_COLORS.get(name, None),
                    label=f"{name} (RMS {rms:.2f} N·m)")
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_ylabel(f"j{i + 1} [N·m]")
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=6, frameon=False)
    axes[-1, 0].set_xlabel("t [s] (held-out samples; gaps between segments)")
    fig.suptitle("held-out τ̂_ext (free motion: the true value is 0)", fontsize=9)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
