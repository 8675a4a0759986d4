"""Task-space PD control with gravity compensation, Eq. (4) of the paper."""

from __future__ import annotations

import numpy as np

from phantom_ctrl.controllers.base import TaskReference
from phantom_ctrl.controllers.gains import task_gain
from phantom_ctrl.model.terms import DynamicsTerms, State

__all__ = ["PDGravityController"]


class PDGravityController:
    """τ = Jᵀ[K_m(x_d − x) − D_m ẋ] + ĝ (Eq. (4), set-point regulation).

    Args:
        stiffness: K_m [N/m] (Table I: 7.5).
        damping: D_m [N·s/m]; None gives 2·√K_m.
    """

    def __init__(
        self, stiffness: float | np.ndarray = 7.5, damping: float | np.ndarray | None = None
    ):
        self.K = task_gain(stiffness, "stiffness")
        self.D = task_gain(2.0 * np.sqrt(self.K) if damping is None else damping, "damping")

    def reset(self, state0: State) -> None:
        """Stateless: nothing to reset."""

    def compute(self, state: State, reference: TaskReference, terms: DynamicsTerms) -> np.ndarray:
        """Commanded torque (B, n) [N·m]."""
        F = (reference.x - terms.x) @ self.K.T - terms.xdot @ self.D.T
        return np.einsum("bji,bj->bi", terms.J, F) + terms.g
