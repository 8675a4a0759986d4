"""Scoring detectors against a known contact schedule: rates, delays [ms], isolation."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from phantom_ctrl.detection.detector import Detection
from phantom_ctrl.detection.isolation import isolate
from phantom_ctrl.disturbances.collisions import Contact

__all__ = ["Scored", "score_contacts", "false_alarms_per_min", "smallest_reliable"]


@dataclass(frozen=True)
class Scored:
    """Per contact: detected, delay [s] (NaN if missed), isolated link (0 if missed)."""

    detected: np.ndarray
    delay_s: np.ndarray
    isolated: np.ndarray


def score_contacts(contacts: Sequence[Contact], alarms: Sequence[Detection], t: np.ndarray,
                   r: np.ndarray, threshold: np.ndarray, late_s: float = 0.1,
                   window_s: float = 0.03) -> Scored:
    """Match alarms to contacts: the first alarm in [t0, t0 + T + late_s] detects a contact.

    The link is isolated (:func:`~phantom_ctrl.detection.isolation.isolate`) on the residual
    r (T, n) over ``window_s`` after the alarm.
    """
    times = np.array([a.t for a in alarms])
    n = len(contacts)
    det, delay, iso = np.zeros(n, bool), np.full(n, np.nan), np.zeros(n, int)
    for i, c in enumerate(contacts):
        hit = np.nonzero((times >= c.t0) & (times <= c.t0 + c.duration + late_s))[0]
        if hit.size:
            ta = times[hit[0]]
            det[i], delay[i] = True, ta - c.t0
            sel = (t >= ta) & (t <= ta + window_s)
            iso[i] = isolate(r[sel], threshold)
    return Scored(det, delay, iso)


def false_alarms_per_min(alarms: Sequence[Detection], duration_s: float) -> float:
    """Alarms on a contact-free run, per minute [1/min]."""
    return 60.0 * len(alarms) / duration_s


def smallest_reliable(levels: np.ndarray, rates: np.ndarray, level: float = 0.95) -> float | None:
    """The smallest force level [N] from which every larger level is detected ≥ ``level``."""
    ok = np.asarray(rates) >= level
    for i in range(len(levels)):
        if ok[i:].all():
            return float(levels[i])
    return None
