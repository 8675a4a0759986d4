"""Matplotlib figures shared by the experiments (the Agg backend unless one is already active)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from phantom_ctrl.log import RunLog

__all__ = ["plot_separation", "pyplot", "save_figure"]


def pyplot() -> Any:
    """matplotlib.pyplot, on the Agg backend for scripts (notebooks keep theirs)."""
    import sys

    import matplotlib

    if "matplotlib.pyplot" not in sys.modules and "ipykernel" not in sys.modules:
        matplotlib.use("Agg")  # headless scripts and the CLI; notebooks keep their backend
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig: Any, path: Any, dpi: int = 120) -> None:
    """Save a figure and close it (experiments make many; keep memory flat)."""
    fig.savefig(path, dpi=dpi)
    pyplot().close(fig)


def plot_separation(tests: Mapping[str, RunLog], observer: str = "ndob") -> Any:
    """True τ_ext, the separated τ̂_ext = τ̂_dist − NN and the observer alone, per joint."""
    plt = pyplot()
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
