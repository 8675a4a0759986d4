"""Identification data: logged or simulated joint samples, and their conditioning.

Conditioning (docs/algorithms.md §7): a zero-phase Butterworth low-pass (``butter`` + ``filtfilt``)
on θ (or on θ̇ when it was measured) and central differences for the missing θ̇, θ̈
(:func:`condition`); the *same* filter on τ and on the regressor columns (parallel filtering),
edge trimming and decimation happen in :func:`identification.estimation.identify`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from scipy.signal import butter, filtfilt

from phantom_ctrl.errors import ConfigError, ShapeError
from phantom_ctrl.io.log import RunLog, read_log
from phantom_ctrl.model.robot import RobotModel

__all__ = ["JointData", "from_log", "simulate_data", "condition", "lowpass"]


@dataclass(frozen=True)
class JointData:
    """Joint samples of one run, arrays of shape (K, n).

    Attributes:
        t: Sample times, shape (K,), uniformly spaced [s].
        q: Actuated positions [rad].
        tau: Applied (measured) torques [N·m].
        v: Velocities [rad/s], or None if to be differentiated from q.
        a: Accelerations [rad/s²], or None if to be differentiated.
    """

    t: np.ndarray
    q: np.ndarray
    tau: np.ndarray
    v: np.ndarray | None = None
    a: np.ndarray | None = None

    def __post_init__(self) -> None:
        K = self.t.shape[0]
        for name in ("q", "tau", "v", "a"):
            x = getattr(self, name)
            if x is not None and (x.ndim != 2 or x.shape[0] != K or x.shape != self.q.shape):
                raise ShapeError(f"{name} must have shape {self.q.shape}, got {x.shape}")
        if K < 3 or not np.all(np.diff(self.t) > 0):
            raise ShapeError("t must hold >= 3 increasing sample times")

    @property
    def dt(self) -> float:
        """Mean sample period [s]."""
        return float(np.mean(np.diff(self.t)))

    @property
    def complete(self) -> bool:
        """Whether q, v, a and τ are all present."""
        return self.v is not None and self.a is not None


def from_log(
    log: RunLog | str | Path, run: int = 0, torque: str = "tau_cmd", use_velocity: bool = True
) -> JointData:
    """Joint data from a phantom_ctrl RunLog or a Parquet log (columns t, q_i, v_i, tau_cmd_i).

    Args:
        log: A RunLog or the path of a Parquet log.
        run: Which run of a batch.
        torque: Name of the torque signal (the applied torque) [N·m].
        use_velocity: Use the logged v (and a, if present) instead of differentiating q.

    Raises:
        ConfigError: If a needed signal is missing.
    """
    log = read_log(log) if isinstance(log, (str, Path)) else log
    missing = [s for s in ("q", torque) if s not in log.signals]
    if missing:
        raise ConfigError(f"log lacks signal(s) {missing}; available: {sorted(log.signals)}")
    get = lambda s: np.array(log.signals[s][:, run]) if s in log.signals else None  # noqa: E731
    v = get("v") if use_velocity else None
    a = get("a") if use_velocity else None
    q, tau = np.array(log.signals["q"][:, run]), np.array(log.signals[torque][:, run])
    return JointData(np.array(log.t, dtype=float), q, tau, v, a)


def simulate_data(
    robot: RobotModel,
    q: np.ndarray,
    v: np.ndarray,
    a: np.ndarray,
    t: np.ndarray,
    friction: Callable[[np.ndarray], np.ndarray] | None = None,
    noise_q: float = 0.0,
    noise_tau: float = 0.0,
    seed: int = 0,
) -> JointData:
    """Open-loop data: τ = ID(θ, θ̇, θ̈) + τ_f(θ̇), plus optional Gaussian measurement noise.

    Without noise the exact θ̇, θ̈ are returned; with noise only the noisy θ and τ (θ̇, θ̈ are
    then left to :func:`condition`).

    Args:
        robot: The true robot.
        q: Positions (K, n) [rad].
        v: Velocities (K, n) [rad/s].
        a: Accelerations (K, n) [rad/s²].
        t: Sample times (K,) [s].
        friction: Friction torque τ_f(θ̇) (K, n) [N·m] (e.g. ``StribeckFriction.torque``).
        noise_q: Standard deviation of the position noise [rad].
        noise_tau: Standard deviation of the torque noise [N·m].
        seed: Seed of the noise.
    """
    tau = robot.inverse_dynamics(q, v, a)
    if friction is not None:
        tau = tau + friction(v)
    if noise_q == 0.0 and noise_tau == 0.0:
        return JointData(np.asarray(t, float), np.array(q), tau, np.array(v), np.array(a))
    if noise_q < 0 or noise_tau < 0:
        raise ConfigError("noise standard deviations must be >= 0")
    rng = np.random.default_rng(seed)
    q_meas = q + noise_q * rng.standard_normal(q.shape)
    tau_meas = tau + noise_tau * rng.standard_normal(tau.shape)
    return JointData(np.asarray(t, float), q_meas, tau_meas)


def lowpass(x: np.ndarray, dt: float, cutoff: float | None, order: int = 4) -> np.ndarray:
    """Zero-phase Butterworth low-pass along axis 0 (``butter`` + ``filtfilt``).

    Args:
        x: Signal, time along axis 0.
        dt: Sample period [s].
        cutoff: Cutoff frequency [Hz], or None for no filtering.
        order: Filter order (applied forward and backward).

    Raises:
        ConfigError: On a cutoff outside (0, Nyquist).
    """
    if cutoff is None:
        return x
    if not 0 < cutoff < 0.5 / dt:
        raise ConfigError(f"filter cutoff must be in (0, {0.5 / dt:g}) Hz, got {cutoff!r}")
    b, a = butter(order, cutoff * 2 * dt)
    return filtfilt(b, a, x, axis=0)


def _diff(x: np.ndarray, t: np.ndarray, scheme: str) -> np.ndarray:
    if scheme == "central":
        return np.gradient(x, t, axis=0)
    out = np.empty_like(x)
    out[:-1] = np.diff(x, axis=0) / np.diff(t)[:, None]
    out[-1] = out[-2]
    return out


def condition(
    data: JointData, cutoff: float | None = 10.0, order: int = 4, scheme: str = "central"
) -> JointData:
    """Complete the data: filter θ (or the measured θ̇), then central differences for θ̇, θ̈.

    τ is left raw: :func:`identification.estimation.identify` filters τ *and* the regressor
    columns with the same filter (parallel filtering). Complete data is returned unchanged.

    Args:
        data: Raw joint data.
        cutoff: Butterworth cutoff [Hz] (≈ 5–10× the top harmonic), or None for no filtering.
        order: Filter order.
        scheme: ``"central"`` differences, or ``"forward"`` (x_{k+1} − x_k)/h, which inverts
            the simulator's semi-implicit Euler step v_{k+1} = v_k + h·θ̈_k exactly (a log
            written every control period, ``log_every: 1``).

    Returns:
        Complete data (v and a present).
    """
    if scheme not in ("central", "forward"):
        raise ConfigError(f"scheme must be 'central' or 'forward', got {scheme!r}")
    if data.complete:
        return data
    dt = data.dt
    if data.v is None:
        q = lowpass(data.q, dt, cutoff, order)
        v = _diff(q, data.t, scheme)
    else:
        q, v = data.q, lowpass(data.v, dt, cutoff, order)
    a = _diff(v, data.t, scheme)
    return replace(data, q=q, v=v, a=a)
