"""Constant payload weight at the end effector (source-3 of the paper)."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from phantom_ctrl.components import DISTURBANCES, Strict
from phantom_ctrl.disturbances._common import (
    finite_scalar,
    nonnegative,
    task_force_torque,
    unit_vector,
)
from phantom_ctrl.disturbances.base import Effect, Lowered, LoweringContext
from phantom_ctrl.errors import ConfigError, GainError
from phantom_ctrl.model.terms import DynamicsTerms, readonly

__all__ = ["PayloadCfg", "up_axis", "PayloadWeight"]


class PayloadWeight:
    """Weight of a point payload as a constant end-effector force, F = −m·g·up.

    The paper attaches a 22 g payload "along the y-axis" (y is up in the Phantom task frame).
    This models only the weight, as an external force; a rigid point mass that also adds
    inertia belongs to the robot model.

    Args:
        mass: Payload mass m [kg] (paper: 0.022 kg).
        gravity: Gravitational acceleration g [m/s²].
        up_axis: Task-frame direction pointing up, shape (3,); normalised to unit length.
        external: Label of the source (True: counts in τ_ext).
        start_time: The weight acts for t ≥ start_time [s] (a step; 0 = from the start).

    Raises:
        GainError: If mass is negative or gravity is not > 0.
        ConfigError: If start_time is not finite.
        ShapeError: On a wrong ``up_axis`` shape.
        ConfigError: If ``up_axis`` is zero.
    """

    def __init__(
        self,
        mass: float = 0.022,
        gravity: float = 9.81,
        up_axis: tuple[float, float, float] | np.ndarray = (0.0, 1.0, 0.0),
        external: bool = True,
        start_time: float = 0.0,
    ):
        self.mass = nonnegative(mass, "mass")
        self.gravity = nonnegative(gravity, "gravity")
        if self.gravity == 0.0:
            raise GainError("gravity must be > 0")
        self.up_axis = readonly(unit_vector(up_axis, "up_axis"))
        self.external = bool(external)
        self.start_time = finite_scalar(start_time, "start_time")
        self._F = readonly(-self.mass * self.gravity * self.up_axis)
        self._F_batch = readonly(self._F[None].copy())
        self._zero_batch = readonly(np.zeros((1, 3)))

    @property
    def force(self) -> np.ndarray:
        """The constant task-frame force F = −m·g·up, shape (3,) [N] (read-only)."""
        return self._F

    def lowered(self, context: LoweringContext) -> Lowered:
        """The compiled form: the weight from ``start_time`` on, at the substep times."""
        return Lowered.task_force(
            np.where((context.ts >= self.start_time)[:, None], self._F[None], 0.0))

    def reset(self, rng: np.random.Generator) -> None:
        """No internal state; nothing to do."""

    def apply(self, t: float, q: np.ndarray, v: np.ndarray, terms: DynamicsTerms) -> Effect:
        """Return τ = Jᵀ F of the weight (zero before start_time) for the B runs of ``terms``."""
        B = terms.J.shape[0]
        if self._F_batch.shape[0] != B:
            self._F_batch = readonly(np.repeat(self._F[None], B, axis=0))
            self._zero_batch = readonly(np.zeros((B, 3)))
        if t < self.start_time:
            return Effect(tau=np.zeros((B, terms.J.shape[2])), force_task=self._zero_batch)
        return Effect(tau=task_force_torque(terms.J, self._F), force_task=self._F_batch)


class PayloadCfg(Strict):
    """Constant payload [kg] at the end effector: a weight, or a rigid point mass."""

    type: Literal["payload"]
    mass: float = Field(0.022, gt=0)
    rigid: bool = False
    start_time: float = Field(0.0, ge=0)


@DISTURBANCES.register(PayloadCfg)
def _from_config(dc: PayloadCfg, robot, where: str):
    """The payload's weight as a source, or (rigid) no source and its mass [kg] for the plant."""
    if dc.rigid:
        if dc.start_time > 0:
            raise ConfigError(f"{where}: a rigid payload cannot have a start_time")
        return None, dc.mass
    return PayloadWeight(mass=dc.mass, start_time=dc.start_time, up_axis=up_axis(robot)), 0.0


def up_axis(robot) -> np.ndarray:
    """Task-frame unit vector against the model's gravity (y for the PHANToM, z for UR5/Panda).

    Components below 1e-12 (rounding of the task-frame rotation) are zeroed, so the PHANToM's
    device frame gives exactly (0, 1, 0).
    """
    g = np.asarray(robot.pin_model.gravity.linear, dtype=float)
    norm = float(np.linalg.norm(g))
    if norm == 0.0:
        raise ConfigError(f"robot {robot.name!r} has zero gravity: a payload weight is undefined")
    R, _ = robot.task_pose
    up = R.T @ (-g / norm)
    up[np.abs(up) < 1e-12] = 0.0
    return up / np.linalg.norm(up)
