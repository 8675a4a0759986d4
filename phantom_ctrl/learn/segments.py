"""Splitting a recorded log at its gaps and resampling each segment onto the control period.

A stamp interval longer than ``max_gap``·dt is a gap: the log is split there and nothing is
interpolated across it. Within a segment, samples already on the control period (every
interval within 1e-6·dt of dt) are kept as they are; otherwise every signal is linearly
interpolated onto t₀ + m·dt (m = 0, 1, … up to the segment's last stamp). A log without
velocities gets them from the resampled positions as the online estimator does
(:class:`~phantom_ctrl.estimator.Estimator` without ``v``): the backward difference through a
first-order low-pass filter of cutoff ``velocity_cutoff`` [Hz], zero at the segment's start —
the sensors' own step (:func:`phantom_ctrl.sensors.measure_step`), so the replay of such a log
is the online estimate. With ``velocity_cutoff`` None: second-order central differences
(``numpy.gradient``; not causal, smoother on unquantised angles).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from phantom_ctrl.io.robot_logs import JointLog

__all__ = ["Gap", "Segment", "Split", "split_log", "filtered_velocity", "VELOCITY_METHOD",
           "CENTRAL_METHOD"]

#: How velocities are obtained when a log has none (reported in metrics.json).
VELOCITY_METHOD = ("backward differences of the resampled positions through a first-order "
                   "low-pass filter (the online estimator's)")
CENTRAL_METHOD = "central differences of the resampled positions (numpy.gradient, 2nd order)"
_REGULAR = 1e-6  # relative tolerance on dt under which stamps count as already regular


@dataclass(frozen=True)
class Gap:
    """A stamp interval longer than the allowed maximum.

    Attributes:
        t_s: Stamp before the gap [s].
        duration_s: Length of the interval [s].
    """

    t_s: float
    duration_s: float


@dataclass(frozen=True)
class Segment:
    """Samples of one gap-free stretch on the control period.

    Attributes:
        index: Position of the segment in its log (0-based).
        t: Sample times, shape (K,) [s].
        q: Joint positions (K, n) [rad].
        v: Joint velocities (K, n) [rad/s] (logged or differentiated, see the module).
        tau_cmd: Commanded joint torques (K, n) [N·m].
        resampled: Whether the samples were interpolated onto the control period.
    """

    index: int
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tau_cmd: np.ndarray
    resampled: bool

    def __post_init__(self) -> None:
        for a in (self.t, self.q, self.v, self.tau_cmd):
            a.setflags(write=False)

    @property
    def duration_s(self) -> float:
        """Time spanned by the samples [s]."""
        return float(self.t[-1] - self.t[0])


@dataclass(frozen=True)
class Split:
    """A log cut at its gaps.

    Attributes:
        segments: The segments long enough to use.
        short: (t_start [s], duration [s]) of the segments too short to use.
        gaps: Every gap found.
    """

    segments: tuple[Segment, ...]
    short: tuple[tuple[float, float], ...]
    gaps: tuple[Gap, ...]


def split_log(log: JointLog, dt: float, max_gap: float, min_duration_s: float,
              velocity_cutoff: float | None = None) -> Split:
    """Cut ``log`` at gaps longer than ``max_gap``·dt and resample each piece onto dt.

    Args:
        log: The recorded samples (strictly increasing stamps).
        dt: Control period [s].
        max_gap: Longest stamp interval that is not a gap [control periods].
        min_duration_s: Shortest segment kept [s].
        velocity_cutoff: For a log without velocities, the filter cutoff [Hz] of the
            differenced angles (see the module docstring); None = central differences.
    """
    steps = np.diff(log.t)
    cut = np.flatnonzero(steps > max_gap * dt)
    gaps = tuple(Gap(float(log.t[i]), float(steps[i])) for i in cut)
    bounds = np.concatenate([[0], cut + 1, [log.t.size]])
    segments: list[Segment] = []
    short: list[tuple[float, float]] = []
    for lo, hi in zip(bounds[:-1], bounds[1:], strict=True):
        span = float(log.t[hi - 1] - log.t[lo])
        if hi - lo < 3 or span < min_duration_s:
            short.append((float(log.t[lo]), span))
            continue
        segments.append(_segment(log, slice(lo, hi), dt, len(segments) + len(short),
                                 velocity_cutoff))
    return Split(tuple(segments), tuple(short), gaps)


def _segment(log: JointLog, rows: slice, dt: float, index: int,
             velocity_cutoff: float | None) -> Segment:
    t = log.t[rows]
    signals = [log.q[rows], log.tau_cmd[rows]] + ([] if log.v is None else [log.v[rows]])
    regular = bool(np.all(np.abs(np.diff(t) - dt) <= _REGULAR * dt))
    if regular:
        grid, out = np.array(t), [np.array(a) for a in signals]
    else:
        m = int(np.floor((t[-1] - t[0]) / dt + 1e-9))
        grid = t[0] + dt * np.arange(m + 1)
        out = [_interp(grid, t, a) for a in signals]
    q, tau = out[0], out[1]
    if log.v is not None:
        v = out[2]
    elif velocity_cutoff is None:
        v = np.gradient(q, dt, axis=0, edge_order=2)
    else:
        v = filtered_velocity(q, dt, velocity_cutoff)
    return Segment(index, grid, q, v, tau, not regular)


def filtered_velocity(q: np.ndarray, dt: float, cutoff: float) -> np.ndarray:
    """Velocities (K, n) [rad/s] of angles (K, n) [rad] as the online estimator computes them."""
    from phantom_ctrl.sensors import SensorsCfg, measure_step, sensor_arrays

    K, n = q.shape
    a = sensor_arrays(SensorsCfg(velocity_cutoff=cutoff), n, dt, 0)._replace(difference=True)
    q = np.ascontiguousarray(q, dtype=float)
    q_prev, v_filt, qm = q[0].copy(), np.zeros(n), np.empty(n)
    v = np.empty((K, n))
    for k in range(K):
        measure_step(a, k, dt, q[k], v_filt, (q_prev, v_filt), (qm, v[k]))
    return v


def _interp(grid: np.ndarray, t: np.ndarray, a: np.ndarray) -> np.ndarray:
    return np.stack([np.interp(grid, t, a[:, i]) for i in range(a.shape[1])], axis=1)
