"""Figs. 5 and 6 of the paper: the effect of the model error level e on the fNN's separation.

For each e in ``levels`` (paper: 0, 10, 50, 100 %) the framework runs end to end: collect the
free-motion data with Ŝ = (1 − e)S, ĝ = (1 − e)g, train the fNN, and estimate τ_ext on the
figure-eight (Fig. 5) and on the held-out exciting trajectory (Fig. 6). The second way
(``fixed_level``, default 10 %) trains once at that level and tests the same network at every
level: what a user gets when the robot's model error changes after training.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pydantic import Field

from phantom_ctrl.experiments.paper import framework as fw
from phantom_ctrl.experiments.tables import nrmse_header, nrmse_row, nrmse_table
from phantom_ctrl.io.log import RunLog
from phantom_ctrl.learning.separation import SeparationMetrics
from phantom_ctrl.sim.config import SimConfig
from phantom_ctrl.viz.plots import save_figure

__all__ = ["Params", "ModelErrorResult", "run", "plot", "write", "metrics_table"]


class Params(fw.Params):
    """Framework parameters plus the model-error levels (fractions in [0, 1]).

    ``fixed_level``: also test the network trained at this level on every level (None: skip).
    """

    levels: list[float] = Field(default_factory=lambda: [0.0, 0.1, 0.5, 1.0])
    fixed_level: float | None = Field(0.1, ge=0, le=1)


@dataclass(frozen=True)
class ModelErrorResult:
    """Per level e: the test logs (with τ̂_ext) and their metrics.

    ``metrics`` for the network trained at e, ``fixed`` (and its logs ``fixed_logs``) for
    the one trained at ``fixed_level`` (empty without one).
    """

    logs: dict[float, dict[str, RunLog]]
    metrics: dict[float, dict[str, SeparationMetrics]]
    fixed: dict[float, dict[str, SeparationMetrics]]
    fixed_level: float | None = None
    fixed_logs: dict[float, dict[str, RunLog]] = field(default_factory=dict)


def run(
    params: Params,
    base: SimConfig,
    progress: bool = False,
    done: dict[float, Any] | None = None,
) -> ModelErrorResult:
    """Run the framework once per model-error level (``done``: reuse FrameworkResults by e)."""
    logs, metrics, models = {}, {}, {}
    for e in params.levels:
        if done and e in done:
            logs[e], metrics[e], models[e] = done[e].tests, done[e].metrics, done[e].model
            continue
        if not 0.0 <= e <= 1.0:
            from phantom_ctrl.errors import ConfigError

            raise ConfigError(f"params.levels: model error {e} is outside [0, 1]")
        res = fw.run(_at(params, e), base, progress)
        logs[e], metrics[e], models[e] = res.tests, res.metrics, res.model
    fixed: dict[float, dict[str, SeparationMetrics]] = {}
    fixed_logs: dict[float, dict[str, RunLog]] = {}
    f = params.fixed_level
    if f is not None:
        model = models[f] if f in models else fw.run(_at(params, f), base, progress).model
        for e in params.levels:
            fixed_logs[e], fixed[e] = fw.evaluate(_at(params, e), model, logs[e])
    return ModelErrorResult(logs, metrics, fixed, f, fixed_logs)


def _at(params: Params, e: float) -> fw.Params:
    return fw.Params(**dict(params.model_dump(exclude={"levels", "fixed_level"}), model_error=e))


def metrics_table(result: ModelErrorResult) -> str:
    """Markdown: NRMSE [%] per level, test set and joint."""
    first = next(iter(result.metrics.values()))
    n = len(next(iter(first.values())).nrmse)
    rows = [nrmse_header(["model error", "trained at", "test set"], n)]
    ways = [("same e", result.metrics)]
    if result.fixed:
        ways.append((f"{100 * (result.fixed_level or 0):.0f} %", result.fixed))
    for trained, per_level in ways:
        for e, per_set in per_level.items():
            for ts, m in per_set.items():
                rows.append(nrmse_row([f"{100 * e:.0f} %", trained, ts], m.nrmse))
    return nrmse_table(rows)


def plot(result: ModelErrorResult, test_set: str, joint: int = 1,
         skip_s: float = fw.Params.model_fields["skip_s"].default) -> Any:
    """(a) τ̂_ext per level against the truth, (b) the estimation errors, on one joint.

    With a network trained once at ``fixed_level``, (c) the errors of that network at every
    level: where the unlearned change of the model shows. Every level is a shade of the
    fNN's colour (light: e = 0, dark: e = 100 %) with its own line style. The errors'
    y-range ignores the start-up transient before ``skip_s`` [s] (not scored); (b) and (c)
    share it.
    """
    from phantom_ctrl.viz.palette import STYLE_CYCLE, color, shades
    from phantom_ctrl.viz.plots import clip_startup, pyplot

    plt = pyplot()
    fixed = result.fixed_logs if result.fixed_level is not None else {}
    rows = 3 if fixed else 2
    fig, axes = plt.subplots(rows, 1, figsize=(7, 2.6 * rows + 0.4), sharex=True)
    a, b = axes[0], axes[1]
    tone = dict(zip(result.logs, shades("fnn", len(result.logs)), strict=True))
    for k, (e, per_set) in enumerate(result.logs.items()):
        log = per_set[test_set]
        if k == 0:
            a.plot(log.t, log["tau_ext"][:, 0, joint], color=color("truth"), lw=2.2,
                   label="true τ_ext")
        est = log["tau_ext_hat"][:, 0, joint]
        style = {"ls": STYLE_CYCLE[k % 4], "lw": 1.1, "color": tone[e],
                 "label": f"e = {100 * e:.0f} %"}
        a.plot(log.t, est, **style)
        b.plot(log.t, est - log["tau_ext"][:, 0, joint], **style)
    fig_no = 5 if test_set == "figure_eight" else 6
    a.set_title(f"Fig. {fig_no}: fNN separation vs model error ({test_set.replace('_', ' ')})")
    a.set_ylabel(f"joint {joint + 1} τ_ext [N·m]")
    b.set_ylabel("error [N·m]")
    b.set_title("(b) trained at each e", fontsize=9, loc="left")
    limits = clip_startup(b, skip_s)
    if fixed:
        c = axes[2]
        for k, (e, per_set) in enumerate(fixed.items()):
            log = per_set[test_set]
            c.plot(log.t, log["tau_ext_hat"][:, 0, joint] - log["tau_ext"][:, 0, joint],
                   ls=STYLE_CYCLE[k % 4], lw=1.1, color=tone[e], label=f"e = {100 * e:.0f} %")
        c.set_ylabel("error [N·m]")
        c.set_title(f"(c) trained once at e = {100 * (result.fixed_level or 0):.0f} %, "
                    "used at each e", fontsize=9, loc="left")
        both = clip_startup(c, skip_s)
        if limits is not None and both is not None:  # one error scale for (b) and (c)
            lo, hi = min(limits[0], both[0]), max(limits[1], both[1])
            b.set_ylim(lo, hi)
            c.set_ylim(lo, hi)
    axes[-1].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
    handles, labels = a.get_legend_handles_labels()
    a.legend(handles, labels, fontsize=8, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    fig.tight_layout()
    return fig


def write(result: ModelErrorResult, out: Path, note: str | None = None) -> str:
    """Both figures (``note``: their footnote), the table and metrics.json; the summary."""
    from phantom_ctrl.io.output import write_metrics

    save_figure(plot(result, "figure_eight"), out / "fig5_model_error_figure_eight.png",
                note=note)
    save_figure(plot(result, "exciting"), out / "fig6_model_error_exciting.png", note=note)
    table = metrics_table(result)
    write_metrics(out, table, {
        **{f"{e:g}": {k: v.as_dict() for k, v in d.items()} for e, d in result.metrics.items()},
        "trained_at_fixed_level": {f"{e:g}": {k: v.as_dict() for k, v in d.items()}
                                   for e, d in result.fixed.items()},
    })
    return "Figs. 5/6 (fNN external-disturbance NRMSE vs model error):\n" + table
