"""Generic joint-torque disturbance, external or internal."""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal

import numpy as np

from phantom_ctrl.components import DISTURBANCES, Strict
from phantom_ctrl.disturbances.base import Effect, Lowered, LoweringContext
from phantom_ctrl.errors import ConfigError, ShapeError
from phantom_ctrl.model.terms import DynamicsTerms, readonly

__all__ = ["JointTorqueCfg", "JointTorque", "TorqueFunction"]

TorqueFunction = Callable[[float, np.ndarray, np.ndarray, DynamicsTerms], np.ndarray]
"""Signature ``func(t, q, v, terms) -> tau`` with tau of shape (n,) or (B, n) [N·m]."""


class JointTorque:
    """A joint torque acting directly on the plant (``force_task`` is None).

    Args:
        torque: A constant torque, shape (n,) or (B, n) [N·m], or a callable
            ``func(t, q, v, terms)`` returning one (it sees the true state and terms).
        external: True for an external source (counts in τ_ext); False for an internal one
            (the engine counts it in τ_int).

    Raises:
        ShapeError: If a constant torque has a wrong shape or non-finite entries, or, at
            :meth:`apply`, if the torque does not broadcast to the state's shape (B, n).
    """

    def __init__(self, torque: np.ndarray | list[float] | TorqueFunction, external: bool = True):
        self.external = bool(external)
        self._func: TorqueFunction | None = torque if callable(torque) else None
        self._const: np.ndarray | None = None
        if self._func is None:
            arr = np.array(torque, dtype=float)
            if arr.ndim not in (1, 2) or arr.shape[-1] == 0:
                raise ShapeError(f"torque must have shape (n,) or (B, n), got {arr.shape}")
            if not np.all(np.isfinite(arr)):
                raise ShapeError("torque contains NaN or inf")
            self._const = readonly(arr)
        self._cache: np.ndarray | None = None

    @property
    def constant(self) -> np.ndarray | None:
        """The constant torque (n,) or (B, n) [N·m] (read-only), or None for a function."""
        return self._const

    def compiled_reason(self, trajectory: object) -> str | None:
        """A torque given as a function runs in Python."""
        if self.constant is None:
            return "a joint torque given as a function is evaluated in Python"
        return None

    def lowered(self, context: LoweringContext) -> Lowered:
        """The compiled form: the constant torque, (1, 1 | B, n) [N·m]."""
        c = self.constant
        assert c is not None  # compiled_reason rejected torque functions
        return Lowered("joint_torque", c.reshape(1, -1 if c.ndim == 2 else 1, c.shape[-1]))

    def reset(self, rng: np.random.Generator) -> None:
        """No internal state; nothing to do."""

    def _broadcast(self, tau: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
        """Broadcast a torque to the state shape (B, n), read-only."""
        try:
            return np.broadcast_to(tau, shape)
        except ValueError as err:
            raise ShapeError(f"torque of shape {np.shape(tau)} does not fit state {shape}") from err

    def apply(self, t: float, q: np.ndarray, v: np.ndarray, terms: DynamicsTerms) -> Effect:
        """Return the joint torque at time t [s] for the state (B, n)."""
        if self._func is not None:
            return Effect(tau=self._broadcast(np.asarray(self._func(t, q, v, terms)), q.shape))
        if self._cache is None or self._cache.shape != q.shape:
            assert self._const is not None
            self._cache = self._broadcast(self._const, q.shape)
        return Effect(tau=self._cache)


class JointTorqueCfg(Strict):
    """Constant joint-torque disturbance [N·m], external or internal."""

    type: Literal["joint_torque"]
    torque: list[float]
    external: bool = True


@DISTURBANCES.register(JointTorqueCfg)
def _from_config(dc: JointTorqueCfg, robot, where: str):
    """A constant joint torque, one value per joint."""
    tau = np.asarray(dc.torque, dtype=float)
    if tau.shape != (robot.nv,):
        raise ConfigError(f"{where}.torque: expected {robot.nv} values, got {tau.size}")
    return JointTorque(tau, external=dc.external), 0.0
