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

from phantom_ctrl.experiments import framework as fw
from phantom_ctrl.learning.factory import make_regressor
from phantom_ctrl.log import RunLog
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


def plot(result: Fig7Result, saturate: bool = False) -> Any:
    """Per condition: the y–x path with the obstacle, contact force and joint-2 torque."""
    from phantom_ctrl.viz.plots import pyplot

    plt = pyplot()
    fig, axes = plt.subplots(3, 2, figsize=(10, 8))
    p = result.params
    for c, cond in enumerate(("ndob", "fnn")):
        log = result.logs.get((cond, saturate))
        if log is None:
            continue
        x, xd = 1e3 * log["x"][:, 0], 1e3 * log["x_des"][:, 0]
        ax = axes[0, c]
        top = max(xd[:, 1].max(), x[:, 1].max()) + 5.0
        ax.axhspan(1e3 * p.point[1], top, color="0.85", label="obstacle (VF)")
        ax.plot(xd[:, 0], xd[:, 1], "k--", lw=1, label="desired")
        ax.plot(x[:, 0], x[:, 1], "C0", lw=1.2, label="end effector")
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("y [mm]")
        ax.set_title(f"Condition {c + 1}: {'NDOB' if cond == 'ndob' else 'fNN'} compensation")
        ax.legend(fontsize=7)
        axes[1, c].plot(log.t, np.linalg.norm(log["F_contact"][:, 0], axis=1), "C3")
        axes[1, c].set_ylabel("contact force [N]")
        axes[2, c].plot(log.t, log["tau_ext"][:, 0, 1], "C2")
        axes[2, c].set_ylabel("joint-2 disturbance torque [N·m]")
        axes[2, c].set_xlabel("time [s]")
        for ax in axes[1:, c]:
            ax.grid(alpha=0.3)
    fig.suptitle(f"Fig. 7: virtual fixture (k = {p.stiffness:.0f} N/m), saturation "
                 f"{'on' if saturate else 'off'}")
    fig.tight_layout()
    return fig


def write(result: Fig7Result, out: Path) -> str:
    """Figures, logs (condition_ndob/fnn.parquet), table, metrics.json; returns the summary."""
    from phantom_ctrl.sim.output import write_metrics

    for sat in result.params.saturation:
        suffix = "_saturated" if sat else ""
        save_figure(plot(result, sat), out / f"fig7_virtual_fixture{suffix}.png")
        for cond in ("ndob", "fnn"):
            result.logs[(cond, sat)].to_parquet(out / f"condition_{cond}{suffix}.parquet")
    table = metrics_table(result)
    metrics = {f"{c}{'_saturated' if s else ''}": contact_metrics(log, result.stiffness_Npm)
               for (c, s), log in result.logs.items()}
    write_metrics(out, table, metrics)
    return "Fig. 7 (virtual fixture):\n" + table
