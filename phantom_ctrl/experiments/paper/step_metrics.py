"""Step-response metrics of an estimate against a known step disturbance."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["StepMetrics", "step_metrics"]


@dataclass(frozen=True)
class StepMetrics:
    """Step-response figures of one estimate.

    Attributes:
        rise_time_ms: 10–90 % rise time [ms].
        settling_time_ms: Time after the step until the error stays within 2 % [ms].
        steady_state_error_Nm: Mean error over the last 20 % of the window [N·m].
        rms_error_Nm: RMS error over the whole window after the step [N·m].
    """

    rise_time_ms: float
    settling_time_ms: float
    steady_state_error_Nm: float
    rms_error_Nm: float


def _first_crossing(t: np.ndarray, y: np.ndarray, level: float) -> float:
    idx = np.flatnonzero(y >= level)
    if idx.size == 0:
        return float("nan")
    i = idx[0]
    if i == 0:
        return float(t[0])
    # linear interpolation between the samples around the crossing
    frac = (level - y[i - 1]) / (y[i] - y[i - 1])
    return float(t[i - 1] + frac * (t[i] - t[i - 1]))


def step_metrics(
    t: np.ndarray, estimate: np.ndarray, truth: np.ndarray, t_step: float, band: float = 0.02
) -> StepMetrics:
    """Metrics of ``estimate`` tracking ``truth`` for a step at ``t_step``.

    Args:
        t: Times [s], shape (K,).
        estimate: Estimated signal [N·m], shape (K,).
        truth: True signal [N·m], shape (K,).
        t_step: Step time [s].
        band: Settling band relative to the step size (2 %).
    """
    after = t >= t_step
    tt, est, tru = t[after] - t_step, estimate[after], truth[after]
    before = truth[t < t_step]
    y0 = float(before[-1]) if before.size else 0.0
    final = float(np.mean(tru[-max(1, len(tru) // 5):]))
    size = final - y0
    sign = 1.0 if size >= 0 else -1.0
    norm = sign * (est - y0)
    r10 = _first_crossing(tt, norm, 0.1 * abs(size))
    r90 = _first_crossing(tt, norm, 0.9 * abs(size))
    err = est - tru
    outside = np.flatnonzero(np.abs(err) > band * abs(size))
    settle = 0.0 if outside.size == 0 else float(tt[min(outside[-1] + 1, len(tt) - 1)])
    tail = err[-max(1, len(err) // 5):]
    return StepMetrics(
        rise_time_ms=1e3 * (r90 - r10),
        settling_time_ms=1e3 * settle,
        steady_state_error_Nm=float(np.mean(tail)),
        rms_error_Nm=float(np.sqrt(np.mean(err**2))),
    )
