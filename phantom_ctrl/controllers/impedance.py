"""Task-space impedance control, Eq. (3) of the paper."""

from __future__ import annotations

import numpy as np

from phantom_ctrl.controllers.base import TaskReference
from phantom_ctrl.controllers.gains import task_gain
from phantom_ctrl.controllers.jacobian import solve_jacobian
from phantom_ctrl.model.terms import DynamicsTerms, State

__all__ = ["ImpedanceController"]


class ImpedanceController:
    """Impedance law of Eq. (3) on the estimate model (M̂, Ŝ, ĝ).

    τ = M̂ J⁻¹(ẍ_d − J̇ q̇) + Ŝ q̇ + ĝ + Jᵀ[D_m(ẋ_d − ẋ) + K_m(x_d − x)]

    Eq. (3) writes the feedforward terms with q̇_d = J⁻¹ẋ_d; we evaluate them at the measured
    q̇ (Ŝ q̇ and J̇ q̇ are what one dynamics pass gives), which is Eq. (3) whenever the robot
    tracks. With M_m = M_x the closed loop is the impedance of Eq. (2).

    Args:
        stiffness: K_m, scalar, (3,) diagonal or (3, 3) [N/m] (Table I: 7.5).
        damping: D_m [N·s/m]; None gives 2·√K_m (Table I: 2√7.5).
        singular_damping: Damping λ of the damped least-squares J⁻¹ used when J is not square
            or is near-singular [m/rad]; 0 uses an exact solve for square J.
    """

    def __init__(
        self,
        stiffness: float | np.ndarray = 7.5,
        damping: float | np.ndarray | None = None,
        singular_damping: float = 0.0,
    ):
        self.K = task_gain(stiffness, "stiffness")
        self.D = task_gain(2.0 * np.sqrt(self.K) if damping is None else damping, "damping")
        self.singular_damping = float(singular_damping)
        self._KT, self._DT = self.K.T.copy(), self.D.T.copy()

    def reset(self, state0: State) -> None:
        """Stateless: nothing to reset."""

    def compute(self, state: State, reference: TaskReference, terms: DynamicsTerms) -> np.ndarray:
        """Commanded torque (B, n) [N·m] for the task reference and estimate-model terms."""
        F = (reference.x - terms.x) @ self._KT + (reference.xdot - terms.xdot) @ self._DT
        qdd_ref = solve_jacobian(terms.J, reference.xddot - terms.Jdot_v, self.singular_damping)
        tau = np.einsum("bij,bj->bi", terms.M, qdd_ref)
        tau += terms.Cv + terms.g + np.einsum("bji,bj->bi", terms.J, F)
        return tau
