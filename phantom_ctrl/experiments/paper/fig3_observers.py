"""Fig. 3 of the paper: disturbance tracking of NDOB, GMO, ESO and DKF side by side.

A controlled constant 22 g payload along the y-axis of the device frame is switched on at
``t_step`` while the robot holds its set point under impedance control. All observers run on the
same simulation (each logged as ``tau_hat_<name>``); the NDOB feeds the compensation. Each
observer's tracking error τ̂ − τ_dist is plotted over time, and rise time (10–90 %), settling
time (2 %), steady-state error and RMS error are tabulated for the joint the payload loads most.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from phantom_ctrl.experiments.paper.step_metrics import StepMetrics, step_metrics
from phantom_ctrl.io.log import RunLog
from phantom_ctrl.sim.config import SimConfig, parse_config
from phantom_ctrl.sim.run import simulate
from phantom_ctrl.viz.plots import save_figure

__all__ = ["Params", "Fig3Result", "run", "plot", "write", "metrics_table"]


class Params(BaseModel):
    """Fig. 3 parameters: payload mass [kg] and the time [s] it is switched on."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    payload_mass: float = Field(0.022, gt=0)
    t_step: float = Field(0.5, gt=0)


@dataclass(frozen=True)
class Fig3Result:
    """The run's log, the loaded joint (0-based) and each observer's step metrics."""

    log: RunLog
    joint: int
    t_step: float
    metrics: dict[str, StepMetrics]


def run(params: Params, base: SimConfig, progress: bool = False) -> Fig3Result:
    """Simulate the payload step with every observer of ``base`` and score them."""
    raw = base.model_dump(mode="json")
    raw["disturbances"] = list(raw.get("disturbances", [])) + [
        {"type": "payload", "mass": params.payload_mass, "start_time": params.t_step}
    ]
    cfg = parse_config(raw)
    log = simulate(cfg)
    truth = log["tau_dist"][:, 0, :]
    joint = int(np.argmax(np.abs(truth[-1] - truth[0])))
    metrics = {}
    for name in (o.name for o in cfg.observer_list()):
        est = log[f"tau_hat_{name}"][:, 0, joint]
        metrics[name] = step_metrics(log.t, est, truth[:, joint], params.t_step)
    return Fig3Result(log, joint, params.t_step, metrics)


def metrics_table(result: Fig3Result) -> str:
    """Markdown table of the step metrics, units in the header."""
    head = ("| observer | rise time 10–90 % [ms] | settling time 2 % [ms] | "
            "steady-state error [N·m] | RMS error [N·m] |\n|---|---|---|---|---|")
    rows = [
        f"| {name} | {m.rise_time_ms:.1f} | {m.settling_time_ms:.1f} | "
        f"{m.steady_state_error_Nm:.2e} | {m.rms_error_Nm:.2e} |"
        for name, m in result.metrics.items()
    ]
    return "\n".join([head, *rows])


def plot(result: Fig3Result, zoom_s: float = 0.1) -> Any:
    """Estimates and tracking errors of every observer on the loaded joint, and the rise zoomed.

    Left: the whole run; right: the ``zoom_s`` [s] after the step, where the observers differ
    (over the whole run their curves lie on top of each other). The legend sits above the
    panels, off the data; each observer has its palette colour.
    """
    from phantom_ctrl.viz.palette import color
    from phantom_ctrl.viz.plots import display_name, pyplot

    plt = pyplot()
    log, j = result.log, result.joint
    fig, axes = plt.subplots(2, 2, figsize=(11, 5.8), sharex="col",
                             gridspec_kw={"width_ratios": [1.3, 1]})
    truth = log["tau_dist"][:, 0, j]
    zoom = (log.t >= result.t_step - 0.1 * zoom_s) & (log.t <= result.t_step + zoom_s)
    for col, keep in enumerate((np.ones_like(zoom), zoom)):
        t = 1e3 * (log.t[keep] - result.t_step) if col else log.t[keep]
        axes[0, col].plot(t, truth[keep], color=color("truth"), lw=2, label="true τ_dist")
        for name in result.metrics:
            est = log[f"tau_hat_{name}"][:, 0, j]
            axes[0, col].plot(t, est[keep], lw=1, color=color(name), label=display_name(name))
            axes[1, col].plot(t, (est - truth)[keep], lw=1, color=color(name),
                              label=display_name(name))
        for ax in axes[:, col]:
            ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel(f"joint {j + 1} disturbance [N·m]")
    axes[1, 0].set_ylabel("tracking error [N·m]")
    axes[1, 0].set_xlabel("time [s]")
    axes[1, 1].set_xlabel(f"time after the step at {result.t_step:g} s [ms]")
    axes[0, 1].set_title(f"zoom: the first {1e3 * zoom_s:.0f} ms after the step", fontsize=10)
    axes[0, 0].set_title(f"Fig. 3: {len(result.metrics)} observers tracking a "
                         f"{1000 * _mass(log):.0f} g payload step", fontsize=10)
    handles, labels = axes[0, 1].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", ncol=len(labels), fontsize=8,
               frameon=False, bbox_to_anchor=(0.5, 1.0))
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    return fig


def _mass(log: RunLog) -> float:
    for d in log.metadata.get("config", {}).get("disturbances", []):
        if d.get("type") == "payload":
            return float(d["mass"])
    return float("nan")


def write(result: Fig3Result, out: Path, note: str | None = None) -> str:
    """Write the figure, the table, metrics.json and the log; return the printed summary.

    ``note``: a footnote under the figure (e.g. that it comes from a quick run).
    """
    from dataclasses import asdict

    from phantom_ctrl.io.output import write_metrics

    save_figure(plot(result), out / "fig3_observers.png", note=note)
    table = metrics_table(result)
    write_metrics(out, table, {k: asdict(m) for k, m in result.metrics.items()})
    result.log.to_parquet(out / "log.parquet")
    return f"Fig. 3 (joint {result.joint + 1}, payload step at {result.t_step} s):\n{table}"
