"""Matplotlib figures shared by the experiments (headless: the Agg backend)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from phantom_ctrl.sim.log import RunLog

__all__ = ["plot_separation"]


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_separation(tests: Mapping[str, RunLog], observer: str = "ndob") -> Any:
    """True τ_ext, the separated τ̂_ext = τ̂_dist − NN and the observer alone, per joint."""
    plt = _plt()
    n = next(iter(tests.values()))["tau_ext"].shape[2]
    fig, axes = plt.subplots(n, len(tests), figsize=(5 * len(tests), 2.2 * n), squeeze=False,
                             sharex="col")
    for c, (name, log) in enumerate(tests.items()):
        for i in range(n):
            ax = axes[i, c]
            ax.plot(log.t, log["tau_hat_" + observer][:, 0, i], color="0.7", lw=1,
                    label=f"{observer.upper()} alone")
            ax.plot(log.t, log["tau_ext"][:, 0, i], "k", lw=1.8, label="true τ_ext")
            ax.plot(log.t, log["tau_ext_hat"][:, 0, i], "C3", lw=1, label="τ̂_ext = NDOB − NN")
            ax.set_ylabel(f"joint {i + 1} [N·m]")
            ax.grid(alpha=0.3)
        axes[0, c].set_title(f"test: {name.replace('_', ' ')}")
        axes[-1, c].set_xlabel("time [s]")
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    return fig
