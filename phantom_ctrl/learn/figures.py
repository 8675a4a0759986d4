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
    zoomed = [k for k in stages if k != "urdf"] or stages
    fig, axes = plt.subplots(n, 2, figsize=(11.0, 1.25 * n + 1.2), sharex=True, squeeze=False)
    for i in range(n):
        for col, names in enumerate((stages, zoomed)):
            ax = axes[i, col]
            if "std" in res and col == 1:
                last = res[stages[-1]][:, i]
                band = 2.0 * res["std"][:, i]
                ax.fill_between(t, last - band, last + band, lw=0, alpha=0.2,
                                color=STAGE_COLORS.get(stages[-1], "tab:green"),
                                label="±2σ of the network")
            for name in names:
                ax.plot(t, res[name][:, i], lw=0.7, color=STAGE_COLORS.get(name, None),
                        label=f"{name}" if i == 0 else None)
            ax.axhline(0.0, color="k", lw=0.5)
            rms = ", ".join(f"{ev[k]['rms_Nm'][i]:.3g}" for k in names)
            ax.set_title(f"j{i + 1}: RMS {rms} N·m", fontsize=7, loc="left", pad=2)
            ax.tick_params(labelsize=7)
        axes[i, 0].set_ylabel(f"j{i + 1} [N·m]", fontsize=8)
    handles, labels = [], []
    for ax in axes[0]:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    fig.legend(handles, labels, loc="upper center", ncol=len(labels), fontsize=8, frameon=False,
               bbox_to_anchor=(0.5, 0.985))
    for ax in axes[-1]:
        ax.set_xlabel("t [s] (held-out samples)", fontsize=8)
    fig.suptitle("held-out τ̂_ext in free motion (the true value is 0): every stage (left), "
                 "zoomed on the identified model (right)", fontsize=9, y=0.999)
    fig.tight_layout(rect=(0, 0, 1, 0.965))
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
