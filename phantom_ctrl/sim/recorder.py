"""Preallocated log buffers filled by the engine every ``log_every`` control periods."""

from __future__ import annotations

from typing import Any

import numpy as np

from phantom_ctrl.io.log import JOINT_SIGNALS, TASK_SIGNALS, RunLog

__all__ = ["Recorder"]


class Recorder:
    """Buffers of shape (K, B, d) for the logged signals.

    Args:
        n_rows: Number of logged rows K.
        B: Number of runs.
        n: Number of joints.
        estimates: Names of the extra per-joint estimate signals (``tau_hat_ndob``, ...).
        task_extra: Names of extra task-space signals (``x_meas``, ...).
    """

    JOINT = JOINT_SIGNALS
    TASK = TASK_SIGNALS

    def __init__(self, n_rows: int, B: int, n: int, estimates: tuple[str, ...] = (),
                 task_extra: tuple[str, ...] = ()):
        self.t = np.zeros(n_rows)
        self.buf: dict[str, np.ndarray] = {}
        for name in self.JOINT:
            self.buf[name] = np.zeros((n_rows, B, n))
        for name in self.TASK:
            self.buf[name] = np.zeros((n_rows, B, 3))
        for name in estimates:
            self.buf[name] = np.zeros((n_rows, B, n))
        for name in task_extra:
            self.buf[name] = np.zeros((n_rows, B, 3))
        self.row = 0

    def record(self, t: float, **signals: np.ndarray) -> None:
        """Store one row; every buffer must be given."""
        r = self.row
        self.t[r] = t
        for name, value in signals.items():
            self.buf[name][r] = value
        self.row += 1

    def finish(self, metadata: dict[str, Any]) -> RunLog:
        """Freeze the recorded rows into a RunLog."""
        r = self.row
        return RunLog(self.t[:r].copy(), {k: v[:r].copy() for k, v in self.buf.items()}, metadata)
