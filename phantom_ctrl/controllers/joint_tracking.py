"""Joint-space tracking: PD plus the model's inverse dynamics of the reference.

What a real identification experiment runs to follow an exciting joint trajectory::

    τ = M̂(q) q̈_d + Ŝ(q, q̇) q̇ + ĝ(q) + K_p (q_d − q) + K_d (q̇_d − q̇)

on the controller's model (the URDF's, terms given by the engine at the measured state). The
controller samples its joint-space trajectory itself at the state's time (the engine hands
controllers a task-space reference, which does not fix a redundant arm's joints); it is
composed by an experiment, not built from a ``controller:`` section.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydantic import Field

from phantom_ctrl.components import Gain, Strict
from phantom_ctrl.controllers.base import TaskReference
from phantom_ctrl.errors import ConfigError, GainError
from phantom_ctrl.model.terms import DynamicsTerms, State
from phantom_ctrl.trajectories.base import Trajectory

__all__ = ["JointTrackingCfg", "JointTrackingController"]


class JointTrackingCfg(Strict):
    """Gains of :class:`JointTrackingController`, one value or one per joint.

    Attributes:
        stiffness: K_p [N·m/rad].
        damping: K_d [N·m·s/rad].
    """

    stiffness: Gain = Field(default_factory=lambda: [600.0, 600.0, 600.0, 600.0, 250.0,
                                                     150.0, 50.0])
    damping: Gain = Field(default_factory=lambda: [50.0, 50.0, 50.0, 50.0, 30.0, 25.0, 15.0])


def _gain(value: float | Sequence[float], n: int, name: str) -> np.ndarray:
    a = np.asarray(value, dtype=float)
    if a.ndim == 0:
        a = np.full(n, float(a))
    if a.shape != (n,):
        raise ConfigError(f"{name}: expected one value or {n} (one per joint), got {a.size}")
    if not np.all(np.isfinite(a)) or np.any(a < 0):
        raise GainError(f"{name} must be finite and >= 0, got {a.tolist()}")
    return a.copy()


class JointTrackingController:
    """PD plus inverse dynamics of a joint-space reference (module docstring).

    Args:
        trajectory: A joint-space trajectory (``sample`` gives ``space == "joint"``).
        n: Number of joints.
        stiffness: K_p [N·m/rad], scalar or (n,).
        damping: K_d [N·m·s/rad], scalar or (n,).

    Raises:
        ConfigError: On a task-space trajectory or gains of the wrong length.
        GainError: On negative or non-finite gains.
    """

    def __init__(
        self,
        trajectory: Trajectory,
        n: int,
        stiffness: float | Sequence[float],
        damping: float | Sequence[float],
    ):
        if trajectory.sample(np.zeros(1)).space != "joint":
            raise ConfigError("the joint tracking controller needs a joint-space trajectory")
        self.trajectory = trajectory
        self.Kp = _gain(stiffness, n, "stiffness")
        self.Kd = _gain(damping, n, "damping")

    def reset(self, state0: State) -> None:
        """Stateless: nothing to reset."""

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q_d, q̇_d, q̈_d) at time t [s], each (B, n) [rad, rad/s, rad/s²]."""
        ref = self.trajectory.sample(np.array([t]))
        return ref.pos[0], ref.vel[0], ref.acc[0]

    def compute(self, state: State, reference: TaskReference, terms: DynamicsTerms) -> np.ndarray:
        """Commanded torque (B, n) [N·m]; the task-space ``reference`` is not used."""
        q_d, v_d, a_d = self.reference(state.t)
        feedforward = np.einsum("bij,bj->bi", terms.M, np.broadcast_to(a_d, state.q.shape))
        return (feedforward + terms.Cv + terms.g + self.Kp * (q_d - state.q)
                + self.Kd * (v_d - state.v))
