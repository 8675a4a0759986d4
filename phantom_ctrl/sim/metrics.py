"""Summary metrics of a RunLog: tracking error and estimate errors, with units in the keys."""

from __future__ import annotations

from typing import Any

import numpy as np

from phantom_ctrl.io.log import RunLog

__all__ = ["summarize", "format_summary"]


def tracking_rms_mm(log: RunLog) -> np.ndarray:
    """RMS of the task-space tracking error |x − x_des| per run [mm]."""
    err = np.linalg.norm(log["x"] - log["x_des"], axis=2)
    return 1e3 * np.sqrt(np.mean(err**2, axis=0))


def summarize(log: RunLog) -> dict[str, Any]:
    """Per-run metrics: tracking RMS [mm] and each estimate's RMS error [N·m] per joint."""
    out: dict[str, Any] = {
        # samples × log interval: the simulated horizon (the last sample is one interval early)
        "duration_s": float(len(log.t) * (log.t[1] - log.t[0])) if len(log.t) > 1 else 0.0,
        "n_runs": log.n_runs,
        "tracking_rms_mm": tracking_rms_mm(log).tolist(),
        "max_contact_force_N": np.linalg.norm(log["F_contact"], axis=2).max(axis=0).tolist(),
    }
    for name in log.signals:
        if name.startswith("tau_hat_"):
            err = log[name] - log["tau_dist"]
            out[f"{name}_rms_error_Nm"] = np.sqrt(np.mean(err**2, axis=0)).tolist()
    if "tau_ext_hat" in log.signals:
        err = log["tau_ext_hat"] - log["tau_ext"]
        out["tau_ext_hat_rms_error_Nm"] = np.sqrt(np.mean(err**2, axis=0)).tolist()
    return out


def format_summary(metrics: dict[str, Any]) -> str:
    """Human-readable lines for the CLI (units in every line)."""
    lines = [f"runs: {metrics['n_runs']}, simulated {metrics['duration_s']:.2f} s each"]
    rms = np.asarray(metrics["tracking_rms_mm"])
    lines.append(
        f"tracking RMS error: mean {rms.mean():.4f} mm, max {rms.max():.4f} mm over runs"
    )
    fc = np.asarray(metrics["max_contact_force_N"])
    if fc.max() > 0:
        lines.append(f"peak contact force: {fc.max():.3f} N")
    for key, val in metrics.items():
        if key.endswith("_rms_error_Nm"):
            arr = np.asarray(val)
            joints = ", ".join(f"{x:.2e}" for x in arr.mean(axis=0))
            lines.append(f"{key[:-len('_rms_error_Nm')]} RMS error per joint: [{joints}] N·m")
    return "\n".join(lines)
