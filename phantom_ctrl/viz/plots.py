"""Matplotlib figures shared by the experiments (the Agg backend unless one is already active)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from phantom_ctrl.io.log import RunLog

__all__ = [
    "clip_startup",
    "display_name",
    "equal_aspect_paths",
    "log_ticks",
    "plot_separation",
    "pyplot",
    "add_note",
    "figure_note",
    "save_figure",
    "CLIPPED_NOTE",
]

CLIPPED_NOTE = "start-up transient (t < {skip:g} s) clipped"
_NOTE_TAG = "phantom_ctrl-note"  # the gid of a figure's footnote (one per figure)


def pyplot() -> Any:
    """matplotlib.pyplot, on the Agg backend for scripts (notebooks keep theirs)."""
    import sys

    import matplotlib

    if "matplotlib.pyplot" not in sys.modules and "ipykernel" not in sys.modules:
        matplotlib.use("Agg")  # headless scripts and the CLI; notebooks keep their backend
    import matplotlib.pyplot as plt

    return plt


def add_note(fig: Any, note: str) -> None:
    """Write ``note`` under the figure, bottom left, in small grey (e.g. "quick run")."""
    fig.text(0.005, -0.005, note, ha="left", va="top", fontsize=7.5, color="0.3",
             gid=_NOTE_TAG)


def figure_note(fig: Any) -> str | None:
    """The footnote written by :func:`add_note` (or :func:`save_figure`), or None."""
    return next((t.get_text() for t in fig.texts if t.get_gid() == _NOTE_TAG), None)


def save_figure(fig: Any, path: Any, dpi: int = 120, note: str | None = None) -> None:
    """Save a figure as a lossless PNG and close it (experiments make many; memory flat).

    Args:
        fig: The figure.
        path: The PNG.
        dpi: Resolution [1/in].
        note: A footnote under the figure (``reproduce --quick`` says "quick run" there),
            also kept in the PNG's ``Comment`` text.
    """
    if note:
        add_note(fig, note)
    fig.savefig(path, dpi=dpi, bbox_inches="tight", pad_inches=0.08,
                metadata={"Comment": note} if note else None)
    pyplot().close(fig)


def plot_separation(tests: Mapping[str, RunLog], observer: str = "ndob",
                    network: str = "fnn") -> Any:
    """True τ_ext, the separated τ̂_ext = τ̂_dist − NN and the observer alone, per joint.

    Args:
        tests: Test logs by name, with ``tau_ext``, ``tau_ext_hat`` and
            ``tau_hat_<observer>`` [N·m].
        observer: The observer whose estimate the network corrects.
        network: The network's palette name (its colour; ``fnn`` for the paper's).
    """
    from phantom_ctrl.viz.palette import color

    plt = pyplot()
    n = next(iter(tests.values()))["tau_ext"].shape[2]
    fig, axes = plt.subplots(n, len(tests), figsize=(5 * len(tests), 2.2 * n), squeeze=False,
                             sharex="col")
    who = display_name(observer)
    for c, (name, log) in enumerate(tests.items()):
        for i in range(n):
            ax = axes[i, c]
            ax.plot(log.t, log["tau_hat_" + observer][:, 0, i], color=color(observer), lw=1,
                    alpha=0.8, label=f"{who} alone")
            ax.plot(log.t, log["tau_ext"][:, 0, i], color=color("truth"), lw=1.8,
                    label="true τ_ext")
            ax.plot(log.t, log["tau_ext_hat"][:, 0, i], color=color(network), lw=1,
                    label=f"τ̂_ext = {who} − NN")
            ax.set_ylabel(f"joint {i + 1} [N·m]")
            ax.grid(alpha=0.3)
        axes[0, c].set_title(f"test: {name.replace('_', ' ')}")
        axes[-1, c].set_xlabel("time [s]")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", ncol=3, fontsize=8, frameon=False,
               bbox_to_anchor=(0.5, 1.0))
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    return fig


def clip_startup(ax: Any, skip_s: float, pad: float = 0.08) -> tuple[float, float] | None:
    """Y-range of ``ax`` from its lines' samples at t ≥ ``skip_s`` [s], the scored window.

    The observers start from zero, so the first samples of an estimation error hold a
    start-up spike (ten times the error that follows) that would set the y-range. When the
    range clips it, the plot says so (:data:`CLIPPED_NOTE`) and shades t < ``skip_s``.

    Returns:
        The y-limits set, or None if the axes have no line with samples after ``skip_s``.
    """
    kept, full, t0 = [], [], skip_s
    for line in ax.get_lines():
        t, y = (np.asarray(a, dtype=float) for a in line.get_data())
        if t.size and y.size == t.size:
            kept.append(y[t >= skip_s])
            full.append(y)
            t0 = min(t0, float(t.min()))
    kept = [k for k in kept if k.size]
    if not kept:
        return None
    lo, hi = float(min(k.min() for k in kept)), float(max(k.max() for k in kept))
    margin = pad * (hi - lo) if hi > lo else max(abs(hi), 1e-12)
    limits = (lo - margin, hi + margin)
    ax.set_ylim(*limits)
    if min(f.min() for f in full) < limits[0] or max(f.max() for f in full) > limits[1]:
        ax.axvspan(t0, skip_s, color="0.93", zorder=0)
        ax.text(0.01, 0.97, CLIPPED_NOTE.format(skip=skip_s), transform=ax.transAxes,
                ha="left", va="top", fontsize=7, color="0.3")
    return limits


def equal_aspect_paths(ax: Any) -> None:
    """Equal scales on x and y (a path's shape is its shape: the "8" stays an 8)."""
    ax.set_aspect("equal", adjustable="datalim")


def log_ticks(ax: Any, values: Sequence[float]) -> None:
    """A log x-axis ticked at exactly ``values`` (plain numbers, no 2×10⁰ minor labels)."""
    from matplotlib.ticker import FixedLocator, NullLocator, ScalarFormatter

    ax.set_xscale("log")
    ax.xaxis.set_major_locator(FixedLocator(list(values)))
    ax.xaxis.set_major_formatter(ScalarFormatter())
    ax.xaxis.set_minor_locator(NullLocator())


def display_name(name: str) -> str:
    """An observer's display name: ``eso_position`` → ``ESO (position)``, ``ndob`` → ``NDOB``."""
    head, _, rest = name.partition("_")
    return f"{head.upper()} ({rest.replace('_', ' ')})" if rest else head.upper()
