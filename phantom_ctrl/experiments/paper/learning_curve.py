"""The learning curve the paper mentions (§III-C): fNN accuracy vs the number of trajectories.

One free-motion batch of ``max(sizes)`` exciting trajectories is collected; the fNN is trained
on its first N runs for each N in ``sizes`` and scored on the same two test sets.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import Field

from phantom_ctrl.experiments.paper import framework as fw
from phantom_ctrl.learning.factory import make_regressor
from phantom_ctrl.learning.separation import SeparationMetrics
from phantom_ctrl.sim.config import SimConfig
from phantom_ctrl.viz.plots import save_figure

__all__ = ["Params", "LearningCurveResult", "run", "plot", "write", "metrics_table"]


class Params(fw.Params):
    """Framework parameters plus the training-set sizes (numbers of trajectories)."""

    sizes: list[int] = Field(default_factory=lambda: [1, 2, 4, 8, 16, 38])


@dataclass(frozen=True)
class LearningCurveResult:
    """Per training-set size: metrics per test set, training time [s]; trajectory length [s]."""

    metrics: dict[int, dict[str, SeparationMetrics]]
    train_seconds: dict[int, float]
    train_duration_s: float | None = None


def run(
    params: Params,
    base: SimConfig,
    progress: bool = False,
    data: Any = None,
    tests: dict[str, Any] | None = None,
) -> LearningCurveResult:
    """Collect once, train on nested subsets, score each (``data``/``tests`` may be reused)."""
    if not params.sizes or min(params.sizes) < 1:
        from phantom_ctrl.errors import ConfigError

        raise ConfigError("params.sizes: give positive numbers of trajectories")
    if data is None:
        big = params.model_copy(update={"n_train": max(params.sizes)})
        data = fw.collect_training(big, base, progress)
    if len(data.runs) < max(params.sizes):
        from phantom_ctrl.errors import ConfigError

        raise ConfigError(f"params.sizes: the dataset has only {len(data.runs)} trajectories")
    tests = fw.simulate_tests(params, base) if tests is None else tests
    metrics, seconds = {}, {}
    for n in sorted(set(params.sizes)):
        sub = data.subset(np.arange(n))
        model = make_regressor(params.model)
        t0 = time.perf_counter()
        model.fit(sub.X, sub.y)
        seconds[n] = time.perf_counter() - t0
        metrics[n] = fw.evaluate(params, model, tests)[1]
    return LearningCurveResult(metrics, seconds, float(params.train_duration))


def metrics_table(result: LearningCurveResult) -> str:
    """Markdown: mean NRMSE over joints [%] per size and test set."""
    sets = list(next(iter(result.metrics.values())))
    rows = ["| trajectories | " + " | ".join(f"mean NRMSE {s} [%]" for s in sets)
            + " | train time [s] |", "|---" * (len(sets) + 2) + "|"]
    for n, per_set in result.metrics.items():
        vals = " | ".join(f"{100 * np.nanmean(per_set[s].nrmse):.2f}" for s in sets)
        rows.append(f"| {n} | {vals} | {result.train_seconds[n]:.1f} |")
    return "\n".join(rows)


def plot(result: LearningCurveResult) -> Any:
    """Mean NRMSE vs number of training trajectories (log x, ticked at the sizes run)."""
    from phantom_ctrl.viz.palette import STYLE_CYCLE, color
    from phantom_ctrl.viz.plots import log_ticks, pyplot

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 3.8))
    sizes = list(result.metrics)
    for k, s in enumerate(next(iter(result.metrics.values()))):  # the fNN's colour, per test
        ax.plot(sizes, [100 * np.nanmean(result.metrics[n][s].nrmse) for n in sizes],
                marker="os^D"[k % 4], ls=STYLE_CYCLE[k % 4], color=color("fnn"),
                label=f"{s.replace('_', ' ')} test")
    log_ticks(ax, sizes)
    each = "" if result.train_duration_s is None else f" ({result.train_duration_s:g} s each)"
    ax.set_xlabel(f"number of training trajectories{each}")
    ax.set_ylabel("mean NRMSE of τ̂_ext [%]")
    ax.set_title("fNN learning curve")
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    fig.tight_layout()
    return fig


def write(result: LearningCurveResult, out: Path, note: str | None = None) -> str:
    """Figure (``note``: its footnote), table, metrics.json; returns the summary."""
    from phantom_ctrl.io.output import write_metrics

    save_figure(plot(result), out / "learning_curve.png", note=note)
    table = metrics_table(result)
    write_metrics(out, table, {
        str(n): {k: v.as_dict() for k, v in d.items()} for n, d in result.metrics.items()
    })
    return "Learning curve (fNN):\n" + table
