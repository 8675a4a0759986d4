"""The Disturbance protocol and the Effect bundle it returns."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from phantom_ctrl.model.terms import DynamicsTerms

__all__ = ["Effect", "Disturbance"]


@dataclass(frozen=True)
class Effect:
    """What a disturbance does to the plant at one instant, for B runs.

    Attributes:
        tau: Joint torque acting on the plant, shape (B, n) [N·m]; it enters the plant as
            M q̈ + S q̇ + g + τ_fric = τ + tau.
        force_task: End-effector force in the task frame that produced ``tau`` (τ = Jᵀ F),
            shape (B, 3) [N], or None for pure joint-torque disturbances.
        contact: True if ``force_task`` is an environment contact force (logged as F_contact).
    """

    tau: np.ndarray
    force_task: np.ndarray | None = None
    contact: bool = False


@runtime_checkable
class Disturbance(Protocol):
    """A source of disturbance torque acting on the *true* plant.

    Attributes:
        external: True for external sources (payload, forces, contact, human), False for internal
            ones (they then count in τ_int of the ground truth).
    """

    external: bool

    def reset(self, rng: np.random.Generator) -> None:
        """Re-initialise any random or internal state."""
        ...

    def apply(self, t: float, q: np.ndarray, v: np.ndarray, terms: DynamicsTerms) -> Effect:
        """Evaluate the disturbance at time t [s] on the true state (B, n) and true terms."""
        ...
