"""Human-applied end-effector force from piecewise-linear profiles."""

from __future__ import annotations

import bisect
from typing import Literal

import numpy as np
from pydantic import Field

from phantom_ctrl.components import DISTURBANCES, Strict, Vec3
from phantom_ctrl.disturbances._common import finite_scalar, task_force_torque, unit_vector
from phantom_ctrl.disturbances.base import Effect, Lowered, LoweringContext
from phantom_ctrl.errors import ConfigError, ShapeError
from phantom_ctrl.model.terms import DynamicsTerms, readonly

__all__ = ["HumanCfg", "HumanForce"]


def _profile(times: np.ndarray | list[float], forces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Validate knot times (m,) [s] and forces (m, 3) or (m, B, 3) [N]."""
    t = np.array(times, dtype=float)
    F = np.array(forces, dtype=float)
    if t.ndim != 1 or t.shape[0] < 2:
        raise ShapeError(f"times must have shape (m,) with m >= 2, got {t.shape}")
    if F.ndim not in (2, 3) or F.shape[0] != t.shape[0] or F.shape[-1] != 3:
        raise ShapeError(
            f"forces must have shape ({t.shape[0]}, 3) or ({t.shape[0]}, B, 3), got {F.shape}"
        )
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(F))):
        raise ShapeError("times or forces contain NaN or inf")
    if np.any(np.diff(t) <= 0.0):
        raise ConfigError("times must be strictly increasing")
    return t, F


class HumanForce:
    """A task-frame force at the end effector, linear between knots and zero outside them.

    F(t) interpolates ``forces`` linearly over ``times`` for times[0] ≤ t ≤ times[-1] and is
    zero elsewhere; give zero end knots (as :meth:`ramp_hold_release` does) for a continuous
    profile.

    Args:
        times: Knot times, strictly increasing, shape (m,) with m ≥ 2 [s].
        forces: Knot forces, shape (m, 3) (same for every run) or (m, B, 3) (per run) [N].
        external: Label of the source (True: counts in τ_ext).

    Raises:
        ShapeError: On wrong shapes or non-finite entries.
        ConfigError: If the times are not strictly increasing.
    """

    def __init__(self, times: np.ndarray | list[float], forces: np.ndarray, external: bool = True):
        t, F = _profile(times, forces)
        self.times = readonly(t)
        self.forces = readonly(F)
        self.external = bool(external)
        self._slopes = np.diff(F, axis=0) / np.diff(t).reshape((-1,) + (1,) * (F.ndim - 1))
        self._zero = readonly(np.zeros(F.shape[1:]))
        self._last = t.shape[0] - 2
        self._knots = t.tolist()

    @classmethod
    def ramp_hold_release(
        cls,
        direction: np.ndarray | list[float],
        magnitude: float,
        t_start: float,
        t_ramp: float,
        t_hold: float,
        t_release: float,
        external: bool = True,
    ) -> HumanForce:
        """Ramp from 0 up to ``magnitude`` along ``direction``, hold, then ramp back to 0.

        Knots: 0 at t_start, full at t_start + t_ramp, full until + t_hold, 0 at + t_release.
        A zero ramp (or release) duration gives a step on (or off); zero-length segments are
        dropped, so the profile is then discontinuous at that instant.

        Args:
            direction: Task-frame direction, shape (3,); normalised to unit length.
            magnitude: Force magnitude [N].
            t_start: Onset time [s].
            t_ramp: Duration of the rise (>= 0) [s].
            t_hold: Duration of the plateau (>= 0) [s].
            t_release: Duration of the fall (>= 0) [s].
            external: Label of the source.

        Raises:
            ConfigError: On negative or all-zero durations or a zero direction.
        """
        t0, tr = finite_scalar(t_start, "t_start"), finite_scalar(t_ramp, "t_ramp")
        th, tl = finite_scalar(t_hold, "t_hold"), finite_scalar(t_release, "t_release")
        if min(tr, th, tl) < 0.0 or tr + th + tl <= 0.0:
            raise ConfigError("t_ramp, t_hold and t_release must be >= 0 with a positive sum")
        peak = finite_scalar(magnitude, "magnitude") * unit_vector(direction, "direction")
        zero = np.zeros(3)
        knots = [(t0, zero), (t0 + tr, peak), (t0 + tr + th, peak), (t0 + tr + th + tl, zero)]
        keep = [tr > 0.0, True, th > 0.0, tl > 0.0]
        knots = [k for k, used in zip(knots, keep, strict=True) if used]
        return cls([k[0] for k in knots], np.stack([k[1] for k in knots]), external=external)

    @property
    def per_run(self) -> bool:
        """True if the profile differs per run (forces of shape (m, B, 3))."""
        return self.forces.ndim == 3

    def force(self, t: np.ndarray | float) -> np.ndarray:
        """Evaluate the profile at times (K,) [s]; shape (K, 3) or (K, B, 3) [N]."""
        tt = np.atleast_1d(np.asarray(t, dtype=float))
        i = np.clip(np.searchsorted(self.times, tt, side="right") - 1, 0, self._last)
        dt = (tt - self.times[i]).reshape((-1,) + (1,) * (self.forces.ndim - 1))
        F = self.forces[i] + dt * self._slopes[i]
        F[(tt < self.times[0]) | (tt > self.times[-1])] = 0.0
        return F

    def _force_at(self, t: float) -> np.ndarray:
        """The profile at one time t [s], shape (3,) or (B, 3) [N]."""
        if t < self._knots[0] or t > self._knots[-1]:
            return self._zero
        i = min(bisect.bisect_right(self._knots, t) - 1, self._last)
        return self.forces[i] + (t - self.times[i]) * self._slopes[i]

    def lowered(self, context: LoweringContext) -> Lowered:
        """The compiled form: the force at the substep times (it depends on time only)."""
        return Lowered.task_force(self.force(context.ts))

    def reset(self, rng: np.random.Generator) -> None:
        """No internal state; nothing to do."""

    def apply(self, t: float, q: np.ndarray, v: np.ndarray, terms: DynamicsTerms) -> Effect:
        """Return τ = Jᵀ F(t) for the B runs of ``terms``."""
        B = terms.J.shape[0]
        if self.per_run and self.forces.shape[1] != B:
            raise ShapeError(f"profile has {self.forces.shape[1]} runs, terms have {B}")
        F = self._force_at(t)
        F_batch = F if self.per_run else F[None].repeat(B, 0)
        return Effect(tau=task_force_torque(terms.J, F), force_task=F_batch)


class HumanCfg(Strict):
    """Ramp–hold–release force [N] along ``direction`` at the end effector; times [s]."""

    type: Literal["human"]
    direction: Vec3
    magnitude: float = Field(gt=0)
    t_start: float = Field(1.0, ge=0)
    t_ramp: float = Field(0.5, ge=0)
    t_hold: float = Field(2.0, ge=0)
    t_release: float = Field(0.5, ge=0)


@DISTURBANCES.register(HumanCfg)
def _from_config(dc: HumanCfg, robot, where: str):
    """A ramp–hold–release push."""
    return HumanForce.ramp_hold_release(dc.direction, dc.magnitude, dc.t_start, dc.t_ramp,
                                        dc.t_hold, dc.t_release), 0.0
