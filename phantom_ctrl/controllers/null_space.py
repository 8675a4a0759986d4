"""Null-space posture damping (and optional stiffness) for redundant arms.

A position task (3 rows of J) leaves n − 3 joint directions free on a 6- or 7-DOF arm: the
end-effector orientation and, for the Panda, the elbow. The impedance law of Eq. (3) does not
act on them, so they drift. This term adds a joint-space posture torque projected so that it
produces no task-space effect::

    τ_null = N τ₀,   τ₀ = K_null (q_home − q) − D_null q̇,   N = I − Jᵀ J̄ᵀ

with one of two generalised inverses of the 3 × n position Jacobian J:

* ``"dynamic"`` (default, Khatib's dynamically consistent inverse on the estimate model):
  J̄ = M̂⁻¹ Jᵀ Λ, Λ = (J M̂⁻¹ Jᵀ + μ I)⁻¹. Then J M̂⁻¹ τ_null = 0 (for μ = 0): the null-space
  torque causes no end-effector *acceleration*, so the task impedance is exactly Eq. (3)'s.
* ``"simple"``: J̄ = Jᵀ (J Jᵀ + λ² I)⁻¹, N symmetric. Then J τ_null = 0 (for λ = 0): the
  static task force (J Jᵀ)⁻¹ J τ_null it maps to is zero, but it can accelerate the end
  effector through the off-diagonal inertia.

Near a singularity Λ (or (JJᵀ)⁻¹) blows up; ``singular_damping`` λ [m] regularises it (for the
dynamic inverse μ = λ² · tr(M̂⁻¹)/n [1/kg], the same relative damping). For a square J the
projector is zero and the term vanishes.
"""

from __future__ import annotations

import numpy as np

from phantom_ctrl.errors import GainError, ShapeError
from phantom_ctrl.model.terms import DynamicsTerms, State

__all__ = ["NullSpacePosture", "null_space_torque"]

PROJECTORS = ("dynamic", "simple")


def _joint_gain(value: float | np.ndarray, name: str) -> np.ndarray:
    a = np.array(value, dtype=float).reshape(-1)
    if a.size == 0 or not np.all(np.isfinite(a)) or np.any(a < 0):
        raise GainError(f"{name} must be a finite scalar or per-joint vector >= 0, got {value!r}")
    a.setflags(write=False)
    return a


def null_space_torque(
    tau0: np.ndarray, J: np.ndarray, M: np.ndarray, projector: str = "dynamic",
    singular_damping: float = 0.0,
) -> np.ndarray:
    """Project joint torques τ₀ (B, n) [N·m] into the null space of the task Jacobian.

    Args:
        tau0: Joint torques to project, shape (B, n) [N·m].
        J: Task (position) Jacobians, shape (B, m, n) [m/rad].
        M: Inertia matrices of the estimate model, shape (B, n, n) [kg·m²] (``"dynamic"``).
        projector: ``"dynamic"`` (J M⁻¹ N = 0) or ``"simple"`` (J^{T+} N = 0).
        singular_damping: λ [m] regularising the m × m inverse near singularities.

    Returns:
        τ_null = τ₀ − Jᵀ f, shape (B, n) [N·m], with f the task force that τ₀ would produce.
    """
    m = J.shape[1]
    Jt = J.transpose(0, 2, 1)
    if projector == "simple":
        A = J @ Jt + singular_damping**2 * np.eye(m)
        w = np.einsum("bij,bj->bi", J, tau0)
    else:
        X = np.linalg.solve(M, np.concatenate([tau0[:, :, None], Jt], axis=2))
        mu = singular_damping**2 * np.trace(np.linalg.inv(M), axis1=1, axis2=2) / M.shape[1]
        A = J @ X[:, :, 1:] + mu[:, None, None] * np.eye(m)
        w = np.einsum("bij,bj->bi", J, X[:, :, 0])
    f = np.linalg.solve(A, w[:, :, None])[:, :, 0]
    return tau0 - np.einsum("bij,bj->bi", Jt, f)


class NullSpacePosture:
    """τ_null = N [K_null (q_home − q) − D_null q̇], projected as the module docstring says.

    Args:
        damping: D_null, scalar or per joint [N·m·s/rad], >= 0.
        stiffness: K_null, scalar or per joint [N·m/rad], >= 0 (0: damping only, the posture
            then drifts freely but every null-space motion decays).
        q_home: Posture the stiffness pulls toward (n,) [rad]; None takes each run's
            configuration at :meth:`reset`.
        projector: ``"dynamic"`` or ``"simple"``.
        singular_damping: λ [m] of the projector's inverse (see the module docstring).

    Raises:
        GainError: On negative or non-finite gains, an unknown projector or a negative λ.
    """

    def __init__(
        self,
        damping: float | np.ndarray = 0.0,
        stiffness: float | np.ndarray = 0.0,
        q_home: np.ndarray | None = None,
        projector: str = "dynamic",
        singular_damping: float = 1e-2,
    ):
        if projector not in PROJECTORS:
            raise GainError(f"projector must be one of {PROJECTORS}, got {projector!r}")
        if not (np.isfinite(singular_damping) and singular_damping >= 0):
            raise GainError(f"singular_damping must be >= 0 [m], got {singular_damping}")
        self.D = _joint_gain(damping, "null-space damping")
        self.K = _joint_gain(stiffness, "null-space stiffness")
        self.q_home = None if q_home is None else np.array(q_home, dtype=float).reshape(-1)
        if self.q_home is not None:
            self._check_sizes(self.q_home.size)
        self.projector = projector
        self.singular_damping = float(singular_damping)
        self._home: np.ndarray | None = None

    def reset(self, state0: State) -> None:
        """Fix the posture target: ``q_home`` or the initial configuration of every run."""
        q0 = np.atleast_2d(np.asarray(state0.q, dtype=float))
        n = q0.shape[-1]
        self._check_sizes(n)
        if self.q_home is None:
            self._home = q0.copy()
        elif self.q_home.shape != (n,):
            raise ShapeError(f"null-space q_home has shape {self.q_home.shape}, expected ({n},)")
        else:
            self._home = np.broadcast_to(self.q_home, q0.shape).copy()

    def _check_sizes(self, n: int) -> None:
        for name, gain in (("damping", self.D), ("stiffness", self.K)):
            if gain.size not in (1, n):
                raise ShapeError(f"null-space {name} has {gain.size} entries for {n} joints")

    def torque(self, state: State, terms: DynamicsTerms) -> np.ndarray:
        """The projected posture torque (B, n) [N·m] on the estimate model's terms."""
        home = state.q if self._home is None else self._home
        tau0 = self.K * (home - state.q) - self.D * state.v
        return null_space_torque(tau0, terms.J, terms.M, self.projector, self.singular_damping)
