"""Fig. 4 of the paper: fNN vs cNN vs NARX estimating the external disturbance.

All three learn τ_int from the same free-motion dataset (38 exciting trajectories, targets
τ_NDOB). fNN and cNN (Bayesian regularisation) map [x, ẋ] → τ_int; NARX (delays 1:2 samples,
trained open loop on the concatenated runs as the paper did) is evaluated in closed loop,
feeding back its own predictions — the only honest deployment, because in contact the true
τ_int is not measurable. τ̂_ext = τ_NDOB − model on the figure-eight and held-out exciting test.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import Field

from phantom_ctrl.experiments.paper import framework as fw
from phantom_ctrl.experiments.tables import nrmse_header, nrmse_row, nrmse_table
from phantom_ctrl.io.log import RunLog
from phantom_ctrl.learning.factory import ModelCfg, make_regressor
from phantom_ctrl.learning.separation import SeparationMetrics, attach_separation, score_log
from phantom_ctrl.sim.config import SimConfig
from phantom_ctrl.viz.plots import save_figure

__all__ = ["Params", "Fig4Result", "run", "plot", "write", "NARXSeparator"]


class Params(fw.Params):
    """Framework parameters plus NARX options (delays in samples)."""

    narx_respect_boundaries: bool = False
    narx_max_epochs: int = Field(200, ge=1)


class NARXSeparator:
    """Closed-loop NARX τ_int estimate over a test log, ``predict_log(log) -> (K, n)``."""

    def __init__(self, narx: Any):
        self.narx = narx

    def predict_log(self, log: RunLog, observer: str) -> np.ndarray:
        """Closed-loop prediction; the initial condition is the observer's first samples."""
        U = np.concatenate([log["x"][:, 0], log["xdot"][:, 0]], axis=1)
        d = self.narx.max_delay_
        return self.narx.predict_closed_loop(U, log[f"tau_hat_{observer}"][:d, 0])


@dataclass(frozen=True)
class Fig4Result:
    """Per model: test logs with τ̂_ext, metrics per test set, training time [s]."""

    logs: dict[str, dict[str, RunLog]]
    metrics: dict[str, dict[str, SeparationMetrics]]
    train_seconds: dict[str, float]


def _fit_narx(params: Params, train: Any) -> Any:
    from phantom_ctrl.learning import NARXRegressor

    narx = NARXRegressor(hidden=params.model.hidden, max_epochs=params.narx_max_epochs,
                         respect_boundaries=params.narx_respect_boundaries,
                         random_state=params.model.random_state)
    order = np.lexsort((train.t, train.run))
    narx.fit(train.X[order], train.y[order], groups=train.run[order])
    return narx


def run(
    params: Params,
    base: SimConfig,
    progress: bool = False,
    train: Any = None,
    tests: dict[str, RunLog] | None = None,
) -> Fig4Result:
    """Collect once, train the three models, separate on both test sets.

    ``train`` (a Dataset) and ``tests`` (test logs) may be passed in to reuse earlier runs.
    """
    train = fw.collect_training(params, base, progress) if train is None else train
    tests = fw.simulate_tests(params, base) if tests is None else tests
    logs: dict[str, dict[str, RunLog]] = {}
    metrics: dict[str, dict[str, SeparationMetrics]] = {}
    seconds: dict[str, float] = {}
    for name, kind in (("fNN", "bayesian"), ("cNN", "cascade")):
        model = make_regressor(ModelCfg(**dict(params.model.model_dump(), type=kind)))
        t0 = time.perf_counter()
        model.fit(train.X, train.y)
        seconds[name] = time.perf_counter() - t0
        logs[name], metrics[name] = fw.evaluate(params, model, tests)
    t0 = time.perf_counter()
    narx = NARXSeparator(_fit_narx(params, train))
    seconds["NARX"] = time.perf_counter() - t0
    logs["NARX"] = {
        k: attach_separation(v, observer=params.observer,
                             tau_nn=narx.predict_log(v, params.observer))
        for k, v in tests.items()
    }
    metrics["NARX"] = {k: score_log(v, params.observer, params.skip_s)
                       for k, v in logs["NARX"].items()}
    return Fig4Result(logs, metrics, seconds)


def metrics_table(result: Fig4Result) -> str:
    """Markdown: NRMSE [%] per model, test set and joint, with the observer-alone baseline."""
    first = next(iter(result.metrics.values()))
    n = len(next(iter(first.values())).nrmse)
    rows = [nrmse_header(["model", "test set"], n, ["train time [s]"])]
    for model, per_set in result.metrics.items():
        for ts, m in per_set.items():
            rows.append(nrmse_row([model, ts], m.nrmse, [f"{result.train_seconds[model]:.1f}"]))
    for ts, m in first.items():
        rows.append(nrmse_row(["NDOB alone", ts], m.baseline_nrmse, ["–"]))
    return nrmse_table(rows)


def plot(result: Fig4Result, joint: int | None = None,
         skip_s: float = fw.Params.model_fields["skip_s"].default) -> Any:
    """τ̂_ext of each model against the truth and its error, every joint, both test sets.

    The paper's claim is about all joints, so every joint gets a row pair (``joint``: only
    that one, 0-based); each legend entry carries the model's NRMSE on that joint, and the
    error panels' y-range ignores the start-up transient before ``skip_s`` [s] (not scored
    either), saying so on the plot.
    """
    from phantom_ctrl.viz.palette import color
    from phantom_ctrl.viz.plots import clip_startup, pyplot

    plt = pyplot()
    sets = list(next(iter(result.logs.values())))
    n = next(iter(result.logs.values()))[sets[0]]["tau_ext"].shape[2]
    joints = list(range(n)) if joint is None else [joint]
    fig, axes = plt.subplots(2 * len(joints), len(sets), squeeze=False, sharex="col",
                             figsize=(5.5 * len(sets), 2.3 * 2 * len(joints)))
    for c, ts in enumerate(sets):
        ref = next(iter(result.logs.values()))[ts]
        for r, j in enumerate(joints):
            top, err = axes[2 * r, c], axes[2 * r + 1, c]
            top.plot(ref.t, ref["tau_ext"][:, 0, j], color=color("truth"), lw=2,
                     label="true τ_ext")
            for model, per_set in result.logs.items():
                log = per_set[ts]
                est = log["tau_ext_hat"][:, 0, j]
                nrmse = 100 * result.metrics[model][ts].nrmse[j]
                top.plot(log.t, est, lw=1, color=color(model), label=f"{model} ({nrmse:.1f} %)")
                err.plot(log.t, est - log["tau_ext"][:, 0, j], lw=1, color=color(model),
                         label=model)
            top.set_ylabel(f"joint {j + 1} τ_ext [N·m]")
            err.set_ylabel(f"joint {j + 1} error [N·m]")
            top.legend(fontsize=7, title="model (NRMSE)", title_fontsize=7, loc="upper left",
                       bbox_to_anchor=(1.0, 1.0))
            clip_startup(err, skip_s)
            for ax in (top, err):
                ax.grid(alpha=0.3)
        which = "every joint" if joint is None else f"joint {joint + 1}"
        axes[0, c].set_title(f"Fig. 4, {ts.replace('_', ' ')} test: {which}")
        axes[-1, c].set_xlabel("time [s]")
    fig.tight_layout()
    return fig


def write(result: Fig4Result, out: Path, note: str | None = None) -> str:
    """Figure (``note``: its footnote), table, metrics.json; returns the summary."""
    from phantom_ctrl.io.output import write_metrics

    save_figure(plot(result), out / "fig4_networks.png", note=note)
    table = metrics_table(result)
    write_metrics(out, table, {
        "train_seconds": result.train_seconds,
        **{m: {k: v.as_dict() for k, v in d.items()} for m, d in result.metrics.items()},
    })
    return "Fig. 4 (external-disturbance NRMSE):\n" + table
