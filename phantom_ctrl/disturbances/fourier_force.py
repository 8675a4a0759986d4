"""Time-varying end-effector force of Eq. (8) of the paper (source-4)."""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import Field

from phantom_ctrl.components import DISTURBANCES, Strict
from phantom_ctrl.disturbances._common import finite_scalar, task_force_torque
from phantom_ctrl.disturbances.base import Effect, Lowered, LoweringContext
from phantom_ctrl.errors import ConfigError, ShapeError
from phantom_ctrl.model.terms import DynamicsTerms, readonly

__all__ = ["FourierForceCfg", "FourierForce"]


def _triple(value: tuple[float, float, float] | np.ndarray, name: str) -> np.ndarray:
    """Validate a finite 3-vector of series parameters."""
    arr = np.array(value, dtype=float)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ShapeError(f"{name} must be 3 finite numbers, got {value!r}")
    return arr


class FourierForce:
    """Time-varying task-frame force of Eq. (8) of the paper.

    With θ_k = 2π n_k τ / t1 − φ_k::

        F_x = a1 sin θ1 + a2 sin θ2 + a3 sin θ3
        F_y = a1 cos θ1 + a2 cos θ2 + a3 cos θ3
        F_z = a1 cos θ1 + a2 sin θ2 + a3 cos θ3

    times ``scale``, with τ = t − start_time and F = 0 for t < start_time. Eq. (8) has no
    φ1; it is 0 here. The paper's defaults are t1 = 10 s, a = (0.1, 0.15, 0.05) N,
    n = (1, 2, 3), φ2 = π/2, φ3 = π. The force is the same for every run.

    Args:
        period: Fundamental period t1 [s].
        amplitudes: a1, a2, a3 [N].
        harmonics: n1, n2, n3 [-].
        phases: φ1, φ2, φ3 [rad].
        scale: Factor applied to the whole force [-].
        start_time: Onset time [s]; the series starts at its own τ = 0 then.
        external: Label of the source (True: counts in τ_ext).

    Raises:
        ConfigError: If period is not > 0 or scale/start_time is not finite.
        ShapeError: If amplitudes, harmonics or phases are not 3 finite numbers.
    """

    def __init__(
        self,
        period: float = 10.0,
        amplitudes: tuple[float, float, float] = (0.1, 0.15, 0.05),
        harmonics: tuple[float, float, float] = (1.0, 2.0, 3.0),
        phases: tuple[float, float, float] = (0.0, 0.5 * np.pi, np.pi),
        scale: float = 1.0,
        start_time: float = 0.0,
        external: bool = True,
    ):
        self.period = finite_scalar(period, "period")
        if self.period <= 0.0:
            raise ConfigError(f"period must be > 0, got {period!r}")
        self.amplitudes = readonly(_triple(amplitudes, "amplitudes"))
        self.harmonics = readonly(_triple(harmonics, "harmonics"))
        self.phases = readonly(_triple(phases, "phases"))
        self.scale = finite_scalar(scale, "scale")
        self.start_time = finite_scalar(start_time, "start_time")
        self.external = bool(external)
        self._w = 2.0 * np.pi * self.harmonics / self.period
        self._sa = self.scale * self.amplitudes
        # F_z takes cos, sin, cos of θ1, θ2, θ3 (Eq. (8)): weights on the sin and cos parts.
        self._z_sin = self._sa * np.array([0.0, 1.0, 0.0])
        self._z_cos = self._sa * np.array([1.0, 0.0, 1.0])
        self._zero = readonly(np.zeros(3))
        self._scalars = tuple(
            tuple(float(v) for v in arr) for arr in (self._w, self.phases, self._sa)
        )

    def force(self, t: np.ndarray | float) -> np.ndarray:
        """Evaluate Eq. (8) at the times ``t`` (K,) [s]; returns the force, shape (K, 3) [N]."""
        tt = np.atleast_1d(np.asarray(t, dtype=float))
        theta = np.multiply.outer(tt - self.start_time, self._w) - self.phases
        s, c = np.sin(theta), np.cos(theta)
        F = np.stack([s @ self._sa, c @ self._sa, s @ self._z_sin + c @ self._z_cos], axis=-1)
        F[tt < self.start_time] = 0.0
        return F

    def _force_at(self, t: float) -> np.ndarray:
        """Eq. (8) at one time t [s], shape (3,) [N] (scalar math: this runs every step)."""
        if t < self.start_time:
            return self._zero
        tau = t - self.start_time
        (w1, w2, w3), (p1, p2, p3), (a1, a2, a3) = self._scalars
        s1, c1 = math.sin(w1 * tau - p1), math.cos(w1 * tau - p1)
        s2, c2 = math.sin(w2 * tau - p2), math.cos(w2 * tau - p2)
        s3, c3 = math.sin(w3 * tau - p3), math.cos(w3 * tau - p3)
        return np.array(
            (a1 * s1 + a2 * s2 + a3 * s3, a1 * c1 + a2 * c2 + a3 * c3, a1 * c1 + a2 * s2 + a3 * c3)
        )

    def lowered(self, context: LoweringContext) -> Lowered:
        """The compiled form: the force at the substep times (it depends on time only)."""
        return Lowered.task_force(self.force(context.ts))

    def reset(self, rng: np.random.Generator) -> None:
        """No internal state; nothing to do."""

    def apply(self, t: float, q: np.ndarray, v: np.ndarray, terms: DynamicsTerms) -> Effect:
        """Return τ = Jᵀ F(t) for the B runs of ``terms``."""
        F = self._force_at(t)
        return Effect(tau=task_force_torque(terms.J, F), force_task=F[None].repeat(terms.batch, 0))


class FourierForceCfg(Strict):
    """Eq. (8) time-varying force [N], scaled, starting at ``start_time`` [s]."""

    type: Literal["fourier_force"]
    scale: float = 1.0
    start_time: float = Field(0.0, ge=0)


@DISTURBANCES.register(FourierForceCfg)
def _from_config(dc: FourierForceCfg, robot, where: str):
    """The Eq. (8) force, scaled."""
    return FourierForce(scale=dc.scale, start_time=dc.start_time), 0.0
