"""The figure-eight test trajectory of Eq. (9) of the paper, in the task frame."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from phantom_ctrl.components import TRAJECTORIES, Strict
from phantom_ctrl.errors import ConfigError
from phantom_ctrl.model.terms import readonly
from phantom_ctrl.trajectories._validate import as_runs, as_times, positive
from phantom_ctrl.trajectories.base import Reference

__all__ = ["FigureEightCfg", "FigureEight", "quintic_blend"]


def quintic_blend(t: np.ndarray, duration: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Quintic blend σ(t) from 0 to 1 over [0, duration] with zero rate and curvature at both ends.

    σ(s) = 10 s³ − 15 s⁴ + 6 s⁵ with s = clip(t / duration, 0, 1).

    Args:
        t: Times, shape (K,) [s].
        duration: Blend duration T > 0 [s].

    Returns:
        σ [-], σ̇ [1/s], σ̈ [1/s²], each of shape (K,).
    """
    s = np.clip(t / duration, 0.0, 1.0)
    sigma = s**3 * (10.0 - 15.0 * s + 6.0 * s**2)
    dsigma = 30.0 * s**2 * (1.0 - s) ** 2 / duration
    ddsigma = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / duration**2
    return sigma, dsigma, ddsigma


class FigureEight:
    """Figure-eight reference of Eq. (9) of the paper, offset by a start position.

    Relative to ``center`` (Eq. (9), ω = 2π / t1)::

        x_d = R sin(ωt) cos(ωt),   y_d = R sin(ωt) + R,   z_d = 0

    so the path spans x ∈ [−R/2, R/2] and y ∈ [0, 2R] around ``center`` and repeats with
    period t1. Velocity and acceleration are analytic.

    The paper's form does not start at rest or at ``center``: at t = 0 the reference is at
    center + (0, R, 0) with velocity (Rω, Rω, 0). It is kept as published. With
    ``ramp_time`` > 0 the offset from ``center`` is scaled by a quintic blend σ(t)
    (:func:`quintic_blend`), so the reference starts at ``center`` at rest and equals Eq. (9)
    exactly for t ≥ ramp_time.

    Args:
        center: Task-frame offset (the start pose's end-effector position), shape (3,) or
            (B, 3) [m].
        R: Amplitude R of Eq. (9) [m] (paper: 0.02 m).
        period: Period t1 of one full cycle [s] (paper: 5 s).
        n_runs: Number of runs B when ``center`` is a single point.
        ramp_time: Duration of the quintic blend-in [s]; 0 (default) keeps the paper's form.

    Raises:
        ConfigError: If R or period is not > 0 or ramp_time is negative.
        ShapeError: On a wrong ``center`` shape.
    """

    def __init__(
        self,
        center: np.ndarray | list[float],
        R: float = 0.02,
        period: float = 5.0,
        n_runs: int = 1,
        ramp_time: float = 0.0,
    ):
        self._center = readonly(as_runs(center, 3, n_runs, "center"))
        self.R = positive(R, "R")
        self.period = positive(period, "period")
        ramp = float(ramp_time)
        if not np.isfinite(ramp) or ramp < 0.0:
            raise ConfigError(f"ramp_time must be finite and >= 0, got {ramp_time!r}")
        self.ramp_time = ramp
        self._omega = 2.0 * np.pi / self.period

    @property
    def center(self) -> np.ndarray:
        """Offset of Eq. (9), shape (B, 3) [m] (read-only)."""
        return self._center

    @property
    def omega(self) -> float:
        """Angular frequency ω = 2π / t1 [rad/s]."""
        return self._omega

    def offset(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Eq. (9) relative to ``center``, without the ramp.

        Args:
            t: Times, shape (K,) [s].

        Returns:
            Position [m], velocity [m/s] and acceleration [m/s²], each of shape (K, 3).
        """
        w, R = self._omega, self.R
        s1, c1 = np.sin(w * t), np.cos(w * t)
        s2, c2 = np.sin(2.0 * w * t), np.cos(2.0 * w * t)
        zero = np.zeros_like(t)
        pos = np.stack([0.5 * R * s2, R * s1 + R, zero], axis=-1)
        vel = np.stack([R * w * c2, R * w * c1, zero], axis=-1)
        acc = np.stack([-2.0 * R * w**2 * s2, -R * w**2 * s1, zero], axis=-1)
        return pos, vel, acc

    def sample(self, t: np.ndarray) -> Reference:
        """Sample the reference at the times ``t`` (K,) [s]; arrays have shape (K, B, 3)."""
        t = as_times(t)
        pos, vel, acc = self.offset(t)
        if self.ramp_time > 0.0:
            sg, dsg, ddsg = (a[:, None] for a in quintic_blend(t, self.ramp_time))
            pos, vel, acc = sg * pos, dsg * pos + sg * vel, ddsg * pos + 2.0 * dsg * vel + sg * acc
        return Reference(
            space="task",
            pos=self._center[None] + pos[:, None, :],
            vel=np.repeat(vel[:, None, :], self._center.shape[0], axis=1),
            acc=np.repeat(acc[:, None, :], self._center.shape[0], axis=1),
        )


class FigureEightCfg(Strict):
    """Eq. (9): amplitude R [m], period t1 [s], about the start pose."""

    type: Literal["figure_eight"]
    R: float = Field(0.02, gt=0)
    period: float = Field(5.0, gt=0)
    ramp_time: float = Field(0.0, ge=0)


@TRAJECTORIES.register(FigureEightCfg)
def _from_config(tc: FigureEightCfg, robot, q_start: np.ndarray, duration: float):
    """The figure-eight about the start pose, and the state (1, n) that starts on it."""
    x0 = robot.fk(q_start)
    # Eq. (9) starts at center + (0, R, 0) moving; start the robot on it, at its velocity.
    center = x0 - np.array([0.0, tc.R, 0.0]) if tc.ramp_time == 0 else x0
    eight = FigureEight(center, R=tc.R, period=tc.period, ramp_time=tc.ramp_time)
    xdot0 = eight.sample(np.zeros(1)).vel[0, 0]
    v0 = np.linalg.lstsq(robot.jacobian(q_start), xdot0, rcond=None)[0]
    return eight, q_start[None, :], v0[None, :]
