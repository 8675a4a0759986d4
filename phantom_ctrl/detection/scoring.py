"""Scoring detectors against a known contact schedule: rates, delays [ms], isolation."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from phantom_ctrl.detection.detector import Detection
from phantom_ctrl.detection.isolation import alarm_episode, isolate
from phantom_ctrl.disturbances.collisions import Contact
from phantom_ctrl.errors import ShapeError

__all__ = ["Scored", "score_contacts", "false_alarms_per_min", "smallest_reliable"]


@dataclass(frozen=True)
class Scored:
    """Per contact: detected, delay [s] (NaN if missed), isolated link (0 if missed).

    Of the missed contacts, ``masked`` ones started while the detector was disarmed (an earlier
    alarm not yet re-armed), ``weak`` ones never pushed the true τ_ext over the threshold on any
    joint (a force nearly along the site Jacobian's null space: Jᵀ F ≈ 0). ``isolable``
    contacts pushed the true τ_ext over the threshold on the joint of the link they act on
    (the last joint with a significant component is then the contact link, so isolation
    by that rule is defined; a force nearly through that joint's axis is not isolable).
    ``isolated_fit``: the link isolated by the contact-point fit (0 if missed), if scored.
    """

    detected: np.ndarray
    delay_s: np.ndarray
    isolated: np.ndarray
    masked: np.ndarray
    weak: np.ndarray
    isolable: np.ndarray | None = None
    isolated_fit: np.ndarray | None = None


def score_contacts(contacts: Sequence[Contact], alarms: Sequence[Detection], t: np.ndarray,
                   r: np.ndarray, threshold: np.ndarray, late_s: float = 0.1,
                   window_s: float = 0.2, armed: np.ndarray | None = None,
                   tau_true: np.ndarray | None = None,
                   links: Sequence[int] | None = None,
                   significance: np.ndarray | None = None, fit: Any = None,
                   q: np.ndarray | None = None, fit_window: int = 0) -> Scored:
    """Match alarms to contacts: the first alarm in [t0, t0 + T + late_s] detects a contact.

    The link is isolated (:func:`~phantom_ctrl.detection.isolation.isolate`) on the residual
    r (T, n) over the alarm episode (:func:`~phantom_ctrl.detection.isolation.alarm_episode`,
    at most ``window_s`` from the alarm). ``armed`` (T,) (the detector's
    :meth:`~phantom_ctrl.detection.detector.ThresholdDetector.armed`) and the true
    ``tau_true`` (T, n) [N·m] classify the missed contacts (``masked``, ``weak``); the
    threshold (n,) or (T, n) [N·m] is the one in force. ``significance`` (n,) or (T, n)
    [N·m] is the level a joint's residual must exceed to count for isolation (default: the
    detection threshold). With ``links`` (the 1-based link of each contact) and ``tau_true``,
    the contacts are also classified ``isolable`` (the true torque on the contact link's
    joint exceeds that level). With a contact-point fit ``fit``
    (:class:`~phantom_ctrl.detection.isolation.ContactFit`) and the measured configurations
    q (T, n) [rad], the link is also isolated by fitting the samples within ``fit_window`` of
    the episode's peak normalised residual (``isolated_fit``).
    """
    if fit is not None and (q is None or np.shape(q) != np.shape(r)):
        raise ShapeError(f"score_contacts: the contact fit needs q of the residual's shape "
                         f"{np.shape(r)}, got {None if q is None else np.shape(q)}")
    times = np.array([a.t for a in alarms])
    n = len(contacts)
    det, delay, iso = np.zeros(n, bool), np.full(n, np.nan), np.zeros(n, int)
    iso_fit = np.zeros(n, int)
    masked, weak, isolable = np.zeros(n, bool), np.zeros(n, bool), np.zeros(n, bool)
    c_t = np.broadcast_to(np.asarray(threshold, dtype=float), r.shape)
    c_s = c_t if significance is None else np.broadcast_to(
        np.asarray(significance, dtype=float), r.shape)
    dt = float(np.median(np.diff(t))) if t.size > 1 else 1.0
    for i, c in enumerate(contacts):
        k0 = min(int(np.searchsorted(t, c.t0)), t.size - 1)
        # t is increasing: the samples with t0 <= t <= t0 + T, as a slice (not a mask over
        # the whole log, which made the sweep over many multipliers slow)
        during = slice(k0 if t[k0] >= c.t0 else t.size,
                       int(np.searchsorted(t, c.t0 + c.duration, side="right")))
        masked[i] = armed is not None and not armed[k0]
        weak[i] = tau_true is not None and not (np.abs(tau_true[during]) > c_t[during]).any()
        if tau_true is not None and links is not None:
            j = links[c.site] - 1
            isolable[i] = bool((np.abs(tau_true[during, j]) > c_s[during, j]).any())
        hit = np.nonzero((times >= c.t0) & (times <= c.t0 + c.duration + late_s))[0]
        if hit.size:
            ta = times[hit[0]]
            det[i], delay[i] = True, ta - c.t0
            ka = min(int(np.searchsorted(t, ta)), t.size - 1)
            ep = alarm_episode(r, c_t, ka, max(1, int(round(window_s / dt))))
            iso[i] = isolate(r[ep], c_s[ep])
            if fit is not None and q is not None:
                k = ep.start + int(np.argmax((np.abs(r[ep]) / c_s[ep]).max(axis=1)))
                w = slice(max(ep.start, k - fit_window), min(ep.stop, k + fit_window + 1))
                iso_fit[i] = fit.isolate(q[w], r[w], c_s[w])
    return Scored(det, delay, iso, masked & ~det, weak & ~det,
                  isolable if tau_true is not None and links is not None else None,
                  iso_fit if fit is not None else None)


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
