"""The set-point HRI figure: displacement and force estimate along each push, per condition."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["plot_hri"]


def plot_hri(result: Any) -> Any:
    """Per condition: normalised displacement along each push, and F̂ vs F along it.

    A condition keeps its palette colour (NDOB grey, the fNNs orange); the pushes are line
    styles; the true force is black. The line F/K_m = 1 (fully compliant) stays inside the
    axes.
    """
    from matplotlib.lines import Line2D

    from phantom_ctrl.experiments.studies.hri_setpoint import LABELS, _push_name, hold_windows
    from phantom_ctrl.viz.palette import STYLE_CYCLE, color
    from phantom_ctrl.viz.plots import pyplot

    plt = pyplot()
    conds = list(result.logs)
    fig, axes = plt.subplots(2, len(conds), figsize=(4.5 * len(conds), 6.5), squeeze=False)
    _, steady = hold_windows(result.params, next(iter(result.logs.values())).t)
    top = 1.12
    for c, cond in enumerate(conds):
        log, ms, tone = result.logs[cond], result.metrics[cond], color(cond)
        for b, m in enumerate(ms):
            d, ls = m.direction, STYLE_CYCLE[b % 4]
            ratio = 1e3 * ((log["x"][:, b] - log["x_des"][:, b]) @ d) / m.expected_mm
            top = max(top, float(np.nanmax(ratio)) + 0.08)
            axes[0, c].plot(log.t, ratio, ls=ls, lw=1.2, color=tone)
            axes[1, c].plot(log.t, log["F_ext"][:, b] @ d, ls=ls, lw=1.0, color=color("truth"))
            axes[1, c].plot(log.t, log["F_ext_hat"][:, b] @ d, ls=ls, lw=1.2, color=tone)
        axes[0, c].axhline(1.0, color=color("truth"), lw=0.8, ls=":")
        axes[0, c].axvspan(log.t[steady][0], log.t[steady][-1], color="0.9")
        axes[0, c].set_title(LABELS[cond], fontsize=10, color=tone)
        axes[0, c].set_ylabel("displacement / (F/K_m) [-]")
        axes[1, c].set_ylabel("force along the push [N]")
        axes[1, c].set_xlabel("time [s]")
        for ax in axes[:, c]:
            ax.grid(alpha=0.3)
    for ax in axes[0]:
        ax.set_ylim(-0.05, top)  # F/K_m = 1 clear of the frame
    grey = color("ndob")
    handles = [Line2D([], [], color=grey, ls=STYLE_CYCLE[b % 4], label=_push_name(m))
               for b, m in enumerate(next(iter(result.metrics.values())))]
    handles += [Line2D([], [], color=color("truth"), lw=0.8, ls=":", label="F/K_m = 1 "
                       "(fully compliant)"),
                Line2D([], [], color="0.9", lw=6, label="scoring window (steady part of the "
                       "push)"),
                Line2D([], [], color=color("truth"), lw=1.0, label="true force F (bottom)"),
                Line2D([], [], color=grey, lw=1.2, label="F̂_ext, in the condition's colour")]
    fig.legend(handles=handles, loc="upper center", ncol=4, fontsize=8, frameon=False,
               bbox_to_anchor=(0.5, 0.955))
    fig.suptitle("Set-point regulation with a human push (K_m impedance), sensorless F̂_ext")
    fig.tight_layout(rect=(0, 0, 1, 0.88))
    return fig
