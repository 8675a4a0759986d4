"""Threshold collision detectors on a per-joint residual, online (step) and offline (logs).

A detector raises an alarm when any joint's residual r_i exceeds its threshold
c_i·s_i(t) for ``hold`` consecutive samples (debounce), and re-arms once every joint has been
below threshold for ``rearm`` seconds. The scale s(t) is 1 for a fixed threshold, or the
learned model's predictive std [N·m] for a confidence-scaled one. The residual is what the
caller feeds: the observer's τ̂ (observer alone) or τ̂_ext = τ̂ − NN(x, ẋ) (separated).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from phantom_ctrl.errors import ConfigError, ShapeError

__all__ = ["Detection", "Detector", "ThresholdDetector", "detect"]


@dataclass(frozen=True)
class Detection:
    """One alarm: its time t [s] and the 1-based joints over threshold at that instant."""

    t: float
    joints: tuple[int, ...]


@runtime_checkable
class Detector(Protocol):
    """A collision detector over one run, fed sample by sample or with a whole log."""

    def reset(self) -> None:
        """Forget the history (start of a run)."""
        ...

    def step(self, t: float, r: np.ndarray, scale: np.ndarray | None = None) -> Detection | None:
        """Feed one sample of the residual r (n,) [N·m]; the alarm raised now, if any."""
        ...

    def run(self, t: np.ndarray, r: np.ndarray, scale: np.ndarray | None = None
            ) -> list[Detection]:
        """Every alarm over a log: times t (T,) [s], residual r (T, n) [N·m]."""
        ...


class ThresholdDetector:
    """|r_i| > c_i·s_i for ``hold`` s; re-armed after ``rearm`` s all below.

    Args:
        threshold: Per-joint thresholds c (n,) [N·m] (or [-] multiples of the scale).
        dt: Sample period [s] of the residual.
        hold: Debounce time [s]: the excess must last this long (0 = one sample).
        rearm: Time [s] every joint must be below threshold before the next alarm.

    Raises:
        ConfigError: On non-positive thresholds or dt, or a negative hold/rearm time.
    """

    def __init__(self, threshold: np.ndarray, dt: float, hold: float = 0.0, rearm: float = 0.2):
        c = np.asarray(threshold, dtype=float).reshape(-1)
        if c.size == 0 or not np.all(np.isfinite(c)) or np.any(c <= 0):
            raise ConfigError(f"threshold must be finite and > 0 per joint, got {c.tolist()}")
        if not dt > 0 or hold < 0 or rearm < 0:
            raise ConfigError(f"need dt > 0, hold >= 0, rearm >= 0; got {dt}, {hold}, {rearm}")
        self.threshold = c
        self.threshold.setflags(write=False)
        self.dt, self.hold, self.rearm = float(dt), float(hold), float(rearm)
        self._n_hold = max(1, int(round(hold / dt)) + 1) if hold > 0 else 1
        self._n_rearm = max(1, int(round(rearm / dt)))
        self.reset()

    def reset(self) -> None:
        """Armed, no excess counted."""
        self._over, self._below, self._armed = 0, 0, True

    def _excess(self, r: np.ndarray, scale: np.ndarray | None) -> np.ndarray:
        r = np.asarray(r, dtype=float)
        if r.shape[-1] != self.threshold.size:
            raise ShapeError(f"residual has {r.shape[-1]} joints, thresholds {self.threshold.size}")
        c = self.threshold if scale is None else self.threshold * np.asarray(scale, dtype=float)
        return np.abs(r) > c

    def step(self, t: float, r: np.ndarray, scale: np.ndarray | None = None) -> Detection | None:
        """Feed one sample (n,); return the alarm raised at this sample, if any."""
        over = self._excess(r, scale)
        if over.any():
            self._over, self._below = self._over + 1, 0
        else:
            self._over, self._below = 0, self._below + 1
            if self._below >= self._n_rearm:
                self._armed = True
        if self._armed and self._over >= self._n_hold:
            self._armed = False
            return Detection(float(t), tuple(int(i) + 1 for i in np.nonzero(over)[0]))
        return None

    def run(self, t: np.ndarray, r: np.ndarray, scale: np.ndarray | None = None
            ) -> list[Detection]:
        """Every alarm over a log (vectorised; the same alarms as :meth:`step` from reset)."""
        t, r = np.asarray(t, dtype=float), np.asarray(r, dtype=float)
        if r.ndim != 2 or r.shape[0] != t.shape[0]:
            raise ShapeError(f"residual must be (T, n) with T = {t.shape[0]}, got {r.shape}")
        over = self._excess(r, scale)
        return [Detection(float(t[k]), tuple(int(i) + 1 for i in np.nonzero(over[k])[0]))
                for k, alarm in self._events(over) if alarm]

    def armed(self, r: np.ndarray, scale: np.ndarray | None = None) -> np.ndarray:
        """Whether the detector is armed when each sample (T,) of a log arrives, from reset.

        A disarmed detector (an alarm less than ``rearm`` s of all-below ago) raises no alarm,
        so a contact that starts then is not detected on its own (it is *masked*).
        """
        over = self._excess(np.asarray(r, dtype=float), scale)
        state = np.zeros(over.shape[0] + 1, dtype=np.int8)  # 0: no change, 1: arm, 2: disarm
        for k, alarm in self._events(over):
            state[k + 1] = 2 if alarm else 1
        state[0] = 1
        idx = np.maximum.accumulate(np.where(state > 0, np.arange(state.size), 0))
        return (state[idx] == 1)[:-1]

    def _events(self, over: np.ndarray) -> list[tuple[int, bool]]:
        """The samples where an alarm is raised (True) or the detector re-arms (False)."""
        anyo = np.asarray(over.any(axis=1), dtype=bool)
        runs_over, runs_below = _run_lengths(anyo), _run_lengths(~anyo)
        candidates = np.nonzero(anyo & (runs_over >= self._n_hold) | ~anyo & (
            runs_below == self._n_rearm))[0]
        events, armed = [], True
        for k in candidates:
            if not anyo[k]:
                if not armed:
                    events.append((int(k), False))
                armed = True
            elif armed:
                armed = False
                events.append((int(k), True))
        return events


def _run_lengths(mask: np.ndarray) -> np.ndarray:
    """At each sample, how many consecutive samples up to it are True (0 where False)."""
    idx = np.arange(mask.size)
    last_false = np.maximum.accumulate(np.where(~mask, idx, -1))
    return np.where(mask, idx - last_false, 0)


def detect(detector: Detector, t: np.ndarray, r: np.ndarray,
           scale: np.ndarray | None = None) -> list[Detection]:
    """Every alarm of a detector over a log, from a reset."""
    detector.reset()
    return detector.run(t, r, scale)
