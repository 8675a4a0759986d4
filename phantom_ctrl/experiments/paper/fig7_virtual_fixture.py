"""Fig. 7 of the paper: a tracking task that runs into a stiff virtual-fixture obstacle.

The figure-eight of Eq. (9) passes through a half-space obstacle (default: the region above
y = 10 mm in the device frame, so the contact force projects mainly onto joint 2).
Condition 1 compensates the NDOB's lumped estimate, which contains the contact force: the
controller cancels the obstacle's push and drives into it. Condition 2 compensates only the
internal part learned by the fNN (trained at 10 % model error): the robot stays compliant, with
a contact force of the order of K_m times the commanded penetration. Each runs with and
without actuator saturation (URDF effort limits).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import Field

from phantom_ctrl.experiments.paper import framework as fw
from phantom_ctrl.io.log import RunLog
from phantom_ctrl.learning.factory import make_regressor
from phantom_ctrl.sim.build import build, load_regressor
from phantom_ctrl.sim.config import SimConfig, parse_config
from phantom_ctrl.viz.plots import save_figure

__all__ = ["Params", "Fig7Result", "run", "plot", "write", "metrics_table", "contact_metrics"]

Vec3 = list[float]


class Params(fw.Params):
    """Framework parameters (for training the fNN) plus the obstacle and task."""

    duration: float = Field(10.0, gt=0)
    point: Vec3 = Field(default_factory=lambda: [0.0, 0.01, 0.0])
    normal: Vec3 = Field(default_factory=lambda: [0.0, -1.0, 0.0])
    stiffness: float = Field(2000.0, gt=0)
    damping: float = Field(5.0, ge=0)
    substeps: int = Field(2, ge=1)
    saturation: list[bool] = Field(default_factory=lambda: [False, True])
    model_file: str | None = None


@dataclass(frozen=True)
class Fig7Result:
    """Logs per (condition, saturated) and the obstacle geometry."""

    logs: dict[tuple[str, bool], RunLog]
    params: Params
    stiffness_Npm: float


def _config(params: Params, base: SimConfig, condition: str, saturate: bool) -> SimConfig:
    raw = base.model_dump(mode="json")
    raw["sim"] = dict(raw["sim"], duration=params.duration, substeps=params.substeps,
                      saturate=saturate)
    raw["estimate"] = dict(raw["estimate"], model_error=params.model_error)
    raw["trajectory"] = {"type": "figure_eight"}
    raw["disturbances"] = [{
        "type": "virtual_fixture", "shape": "halfspace", "point": params.point,
        "normal": params.normal, "stiffness": params.stiffness, "damping": params.damping,
    }]
    if condition == "ndob":
        raw["compensation"] = {"source": "observer", "observer": params.observer}
    else:
        raw["compensation"] = {"source": "learned"}
    return parse_config(raw)


def trained_model(params: Params, base: SimConfig, progress: bool = False) -> Any:
    """The fNN of the framework (trained here, or loaded from ``model_file``)."""
    if params.model_file is not None:
        return load_regressor(params.model_file)
    data = fw.collect_training(params, base, progress)
    model = make_regressor(params.model)
    model.fit(data.X, data.y)
    return model


def run(
    params: Params, base: SimConfig, progress: bool = False, model: Any = None
) -> Fig7Result:
    """Train (or load, or reuse ``model``) the fNN, then run both conditions."""
    model = trained_model(params, base, progress) if model is None else model
    logs = {}
    for saturate in params.saturation:
        for condition in ("ndob", "fnn"):
            cfg = _config(params, base, condition, saturate)
            built = build(cfg, residual_model=model,
                          metadata={"config": cfg.model_dump(mode="json"),
                                    "condition": condition, "saturate": saturate})
            logs[(condition, saturate)] = built.simulation.run(built.q0, built.v0)
    return Fig7Result(logs, params, params.stiffness)


def contact_metrics(log: RunLog, stiffness: float) -> dict[str, float]:
    """Peak and RMS contact force [N] and maximum penetration [mm] of one run."""
    f = np.linalg.norm(log["F_contact"][:, 0], axis=1)
    return {
        "peak_contact_force_N": float(f.max()),
        "rms_contact_force_N": float(np.sqrt(np.mean(f**2))),
        "max_penetration_mm": float(1e3 * f.max() / stiffness),
    }


def metrics_table(result: Fig7Result) -> str:
    """Markdown: per condition and saturation, peak/RMS contact force and penetration."""
    rows = ["| condition | saturation | peak contact force [N] | RMS contact force [N] | "
            "max penetration [mm] |", "|---|---|---|---|---|"]
    for (cond, sat), log in result.logs.items():
        m = contact_metrics(log, result.stiffness_Npm)
        rows.append(f"| {'NDOB (lumped)' if cond == 'ndob' else 'fNN (internal)'} | "
                    f"{'on' if sat else 'off'} | {m['peak_contact_force_N']:.3f} | "
                    f"{m['rms_contact_force_N']:.3f} | {m['max_penetration_mm']:.2f} |")
    return "\n".join(rows)


def _obstacle_label(p: Params) -> tuple[int, bool, str]:
    """(axis, obstacle above the boundary?, label) of the half-space, from the parameters."""
    n = np.asarray(p.normal, dtype=float)
    i = int(np.argmax(np.abs(n)))
    above = n[i] < 0  # the normal points to the free side
    return i, above, f"obstacle: {'xyz'[i]} {'>' if above else '<'} {1e3 * p.point[i]:g} mm"


def _path_panel(ax: Any, log: RunLog, p: Params) -> None:
    """The y–x path, desired and actual, at equal scale, with the obstacle shaded."""
    from phantom_ctrl.viz.palette import color
    from phantom_ctrl.viz.plots import equal_aspect_paths

    x, xd = 1e3 * log["x"][:, 0], 1e3 * log["x_des"][:, 0]
    i, above, label = _obstacle_label(p)
    lo = min(x[:, :2].min(), xd[:, :2].min()) - 5.0
    hi = max(x[:, :2].max(), xd[:, :2].max()) + 5.0
    span = (1e3 * p.point[i], hi) if above else (lo, 1e3 * p.point[i])
    shade = {"color": color("obstacle"), "alpha": 0.18, "lw": 0, "label": label}
    edge = {"color": color("obstacle"), "lw": 1.0}
    if i == 1:
        ax.axhspan(*span, **shade)
        ax.axhline(1e3 * p.point[i], **edge)
    elif i == 0:
        ax.axvspan(*span, **shade)
        ax.axvline(1e3 * p.point[i], **edge)
    ax.plot(xd[:, 0], xd[:, 1], "--", color=color("desired"), lw=1.2, label="desired")
    ax.plot(x[:, 0], x[:, 1], color=color("actual"), lw=1.4, label="end effector")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    equal_aspect_paths(ax)


def _torque_panel(ax: Any, log: RunLog) -> None:
    """Joint-2 external torque: the truth and the estimate τ̂_ext = τ̂_NDOB − NN."""
    from phantom_ctrl.viz.palette import color

    ax.plot(log.t, log["tau_ext"][:, 0, 1], color=color("truth"), lw=1.6, label="true τ_ext")
    if "tau_ext_hat" in log.signals:
        ax.plot(log.t, log["tau_ext_hat"][:, 0, 1], color=color("fnn"), lw=1,
                label="estimate τ̂_NDOB − NN")
    ax.set_ylabel("joint-2 τ_ext [N·m]")
    ax.set_xlabel("time [s]")


def _force_panel(ax: Any, log: RunLog) -> float:
    """|F_contact| [N] on a log axis (the palette's force colour); returns its peak."""
    from phantom_ctrl.viz.palette import color

    f = np.linalg.norm(log["F_contact"][:, 0], axis=1)
    ax.semilogy(log.t, np.maximum(f, 1e-4), color=color("force"), lw=1.2, label="|F_contact|")
    ax.set_ylabel("|F_contact| [N] (log)")
    return float(f.max())


def plot(result: Fig7Result, saturate: bool = False) -> Any:
    """Per condition: the y–x path (equal scale), |F_contact| (shared log axis), joint-2 τ_ext.

    The force panels share one logarithmic axis and the peak ratio is written on them: the
    NDOB condition's contact force is tens of times the fNN condition's. The torque panels
    keep their own y axes (the NDOB's torque is as many times larger), and say so. One
    legend above the panels, off the data.
    """
    from phantom_ctrl.viz.plots import pyplot

    plt = pyplot()
    fig, axes = plt.subplots(3, 2, figsize=(10, 9.5), gridspec_kw={"height_ratios": [1.6, 1, 1]})
    axes[1, 1].sharey(axes[1, 0])
    p, peaks, torque = result.params, {}, {}
    for c, cond in enumerate(("ndob", "fnn")):
        log = result.logs.get((cond, saturate))
        if log is None:
            continue
        _path_panel(axes[0, c], log, p)
        axes[0, c].set_title(f"Condition {c + 1}: {'NDOB' if cond == 'ndob' else 'fNN'} "
                             "compensation")
        peaks[cond] = _force_panel(axes[1, c], log)
        _torque_panel(axes[2, c], log)
        torque[cond] = float(np.abs(log["tau_ext"][:, 0, 1]).max())
        for ax in axes[1:, c]:
            ax.grid(alpha=0.3, which="both")
    axes[1, 0].set_ylim(1e-3, 2 * max(peaks.values(), default=1.0))
    if peaks.get("fnn", 0) > 0 and "ndob" in peaks:
        ratio = peaks["ndob"] / peaks["fnn"]
        for ax in axes[1]:
            ax.text(0.02, 0.95, f"peak: NDOB {peaks['ndob']:.3g} N, fNN {peaks['fnn']:.3g} N "
                    f"(ratio {ratio:.0f}×)", transform=ax.transAxes, va="top", fontsize=8)
    if torque.get("fnn", 0) > 0 and "ndob" in torque:
        for ax in axes[2]:
            ax.set_title(f"y axes not shared: the NDOB's peak |τ_ext| is "
                         f"{torque['ndob'] / torque['fnn']:.0f}× the fNN's", fontsize=8,
                         loc="left")
    handles, labels = [], []
    for ax in (axes[0, 0], axes[1, 0], axes[2, 0]):
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.append(h)
            labels.append(lab)
    fig.legend(handles, labels, loc="upper center", ncol=3, fontsize=8,
               bbox_to_anchor=(0.5, 0.965))
    fig.suptitle(f"Fig. 7: virtual fixture (k = {p.stiffness:.0f} N/m), saturation "
                 f"{'on' if saturate else 'off'}")
    fig.tight_layout(rect=(0, 0, 1, 0.92))
    return fig


def write(result: Fig7Result, out: Path, note: str | None = None) -> str:
    """Figures, logs (condition_ndob/fnn.parquet), table, metrics.json; the summary.

    ``note``: a footnote under the figures (e.g. that they come from a quick run).
    """
    from phantom_ctrl.io.output import write_metrics

    for sat in result.params.saturation:
        suffix = "_saturated" if sat else ""
        save_figure(plot(result, sat), out / f"fig7_virtual_fixture{suffix}.png", note=note)
        for cond in ("ndob", "fnn"):
            result.logs[(cond, sat)].to_parquet(out / f"condition_{cond}{suffix}.parquet")
    table = metrics_table(result)
    metrics = {f"{c}{'_saturated' if s else ''}": contact_metrics(log, result.stiffness_Npm)
               for (c, s), log in result.logs.items()}
    write_metrics(out, table, metrics)
    return "Fig. 7 (virtual fixture):\n" + table
