"""Task-space impedance control, Eq. (3) of the paper."""

from __future__ import annotations

from collections import namedtuple
from typing import Any, Literal

import numpy as np
from pydantic import Field, model_validator

from phantom_ctrl.components import CONTROLLERS, Gain, Strict
from phantom_ctrl.controllers.base import TaskLaw, compiled_law
from phantom_ctrl.controllers.jacobian import DEFAULT_SINGULAR_DAMPING
from phantom_ctrl.controllers.null_space import (
    NullSpaceCfg,
    joint_gains_with,
    null_space_data,
    null_space_from,
    null_space_step,
)
from phantom_ctrl.controllers.pd_gravity import task_force
from phantom_ctrl.controllers.scaled_gains import (
    DEFAULT_DAMPING_RATIO,
    DEFAULT_NATURAL_FREQUENCY,
    StartInertia,
    stiffness_from_frequency,
    task_section_gains,
)
from phantom_ctrl.jit import njit
from phantom_ctrl.linalg import gram, matvec, solve, tmatvec

__all__ = ["ImpedanceController", "ImpedanceCfg", "ImpedanceModel", "ImpedanceData",
           "DEFAULT_SINGULAR_DAMPING", "impedance_step"]



#: The impedance law's parameters: task stiffness K [N/m] and damping D [N·s/m] (3, 3), λ [m]
#: of its J⁻¹ (0: the exact solve of a square J), and its null-space term (a
#: :data:`~phantom_ctrl.controllers.null_space.NullSpaceModel`, or None).
ImpedanceModel = namedtuple("ImpedanceModel", "K D lam null")
#: Its scratch: position and velocity errors, task force, J⁻¹'s 3-vector (3,), JJᵀ (3, 3) and
#: its LU (3, 7), q̈_ref and M̂ q̈_ref (n,), the n × n LU, and the null-space term's scratch.
ImpedanceData = namedtuple("ImpedanceData", "e r F y3 JJt lu3 qdd y lu null")


def _impedance_data(model: ImpedanceModel, n: int) -> ImpedanceData:
    e = np.empty
    return ImpedanceData(e(3), e(3), e(3), e(3), e((3, 3)), e((3, 7)), e(n), e(n),
                         e((n, 2 * n + 1)), None if model.null is None else null_space_data(n))


@compiled_law(ImpedanceModel, _impedance_data)
@njit(cache=True, _nrt=False)
def impedance_step(model, data, inp, tau):  # pragma: no cover - compiled
    """Eq. (3) of one run into ``tau`` [N·m] (+ τ_null), the class docstring's law.

    τ = M̂ J⁻¹(ẍ_d − J̇ q̇) + Ŝq̇ + ĝ + Jᵀ[K(x_d − x) + D(ẋ_d − ẋ)], J⁻¹ the exact solve for
    a square J with ``lam`` = 0, else Jᵀ(JJᵀ + λ²I)⁻¹ (the minimum-norm solution for λ = 0).
    ``model`` an :data:`ImpedanceModel`, ``data`` its :data:`ImpedanceData`, ``inp`` a
    :data:`~phantom_ctrl.controllers.base.ControlInput`.
    """
    n = tau.shape[0]
    e, r, J, lam = data.e, data.r, inp.J, model.lam
    for i in range(3):
        e[i] = inp.xr[i] - inp.x[i]
        r[i] = inp.xdr[i] - inp.xdot[i]
    task_force(model.K, model.D, e, r, data.F)
    tmatvec(J, data.F, tau)
    for i in range(3):
        r[i] = inp.xddr[i] - inp.Jdot_v[i]
    if lam > 0.0 or n != 3:  # (damped) least squares Jᵀ(JJᵀ + λ²I)⁻¹ r
        gram(J, J, lam * lam, data.JJt)
        solve(data.JJt, r, data.y3, data.lu3)
        tmatvec(J, data.y3, data.qdd)
    else:
        solve(J, r, data.qdd, data.lu)
    matvec(inp.M, data.qdd, data.y)
    for i in range(n):
        tau[i] = data.y[i] + (inp.Cv[i] + inp.g[i] + tau[i])
    null_space_step(model.null, data.null, inp.J, inp.A, inp.q, inp.v, inp.home, tau)


class ImpedanceController(TaskLaw):
    """Impedance law of Eq. (3) on the estimate model (M̂, Ŝ, ĝ), for any number of joints.

    τ = M̂ J⁻¹(ẍ_d − J̇ q̇) + Ŝ q̇ + ĝ + Jᵀ[D_m(ẋ_d − ẋ) + K_m(x_d − x)]  (+ τ_null)

    Eq. (3) writes the feedforward terms with q̇_d = J⁻¹ẋ_d; we evaluate them at the measured
    q̇ (Ŝ q̇ and J̇ q̇ are what one dynamics pass gives), which is Eq. (3) whenever the robot
    tracks. With M_m = M_x the closed loop is the impedance of Eq. (2).

    **Position-only task on any arm.** J is the 3 × n *position* Jacobian of the end-effector
    frame origin in the task frame, so the impedance acts on the end-effector position only.
    For the 3-DOF PHANToM J is square and J⁻¹ is the exact inverse (the paper's law). For a
    6/7-DOF arm (UR5, Panda) J⁻¹ is the damped least-squares inverse Jᵀ(JJᵀ + λ²I)⁻¹ and the
    orientation (and the Panda's elbow) is *left free*: it is not servoed, but it is held by
    the optional null-space posture term ``null_space`` (:class:`NullSpacePosture`), which adds
    τ_null = (I − Jᵀ J̄ᵀ)[K_null(q_home − q) − D_null q̇]; with the default dynamically
    consistent J̄ this causes no end-effector acceleration, so the task impedance is unchanged.
    Null-space damping alone makes every self-motion decay; a small posture stiffness also
    keeps the configuration a function of the end-effector position, which the learned
    internal model NN(x, ẋ) relies on.

    **Singularities.** λ = ``singular_damping`` [m] bounds ‖J⁻¹‖ by 1/(2λ). Default (None): the
    exact solve for a square J (the paper's Phantom, bit-identical) and λ = 1e-2 m for a
    non-square J (a relative bias λ²/σ² below 0.2 % at the UR5 and Panda home postures,
    σ_min ≈ 0.3 m). A non-finite torque (an exactly singular square J with λ = 0) raises
    :class:`DivergenceError` naming the time; the controller never returns NaN.

    Args:
        stiffness: K_m, scalar, (3,) diagonal or (3, 3) [N/m] (Table I: 7.5).
        damping: D_m [N·s/m]; None gives 2·√K_m (Table I: 2√7.5).
        singular_damping: λ of the damped least-squares J⁻¹ [m]; None: see above.
        null_space: Null-space posture term for redundant arms, or None (no term).

    Raises:
        GainError: On invalid gains or a negative λ.
    """

    default_stiffness = 7.5  # [N/m]

    def compiled_law(self, n: int) -> ImpedanceModel:
        """The law's parameters for n joints (the compiled step's model)."""
        return ImpedanceModel(*self.law_parts(n))

    def linear_gains(self, J: np.ndarray, M_hat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(K_q, D_q) (n, n): Jᵀ K_m J, Jᵀ D_m J (+ the null-space term's N K_null, N D_null).

        The law linearised at rest about a posture with Jacobian J (3, n) [m/rad] and the
        estimate's M̂ (n, n) [kg·m²] (its null-space projector's).
        """
        return joint_gains_with(self.null_space, J.T @ self.K @ J, J.T @ self.D @ J, J, M_hat)


class ImpedanceCfg(Strict):
    """The ``controller:`` section of the impedance law (Eq. 3), the default controller.

    Attributes:
        stiffness: K_m [N/m], scalar or per axis (Table I: 7.5, the default on the PHANToM);
            null: ω_n² Λ(q0) from the robot's task inertia at the start posture
            (:mod:`~phantom_ctrl.controllers.scaled_gains`), the default on any other robot.
        damping: D_m [N·s/m]; null = 2·√K_m for a given stiffness, 2ζω_n Λ(q0) for a derived
            one.
        natural_frequency: ω_n [rad/s] of the derived gains (task and null space).
        damping_ratio: ζ [-] of the derived gains.
        singular_damping: λ [m] of the damped least-squares J⁻¹ (null: exact for a square J,
            1e-2 m otherwise).
        null_space: Posture damping/stiffness for 6/7-DOF arms, or null (no term; the default
            on any robot but the PHANToM is the derived term).
    """

    type: Literal["impedance"] = "impedance"
    stiffness: Gain | None = 7.5
    damping: Gain | None = None
    natural_frequency: float = Field(DEFAULT_NATURAL_FREQUENCY, gt=0)
    damping_ratio: float = Field(DEFAULT_DAMPING_RATIO, gt=0)
    singular_damping: float | None = Field(None, ge=0)
    null_space: NullSpaceCfg | None = None

    @model_validator(mode="before")
    @classmethod
    def _derive(cls, raw: Any) -> Any:
        return stiffness_from_frequency(raw)


@CONTROLLERS.register(ImpedanceCfg)
def _impedance(cfg: ImpedanceCfg, q_home: np.ndarray,
               start: StartInertia | None = None) -> ImpedanceController:
    K, D = task_section_gains(cfg, start)
    return ImpedanceController(K, D, cfg.singular_damping,
                               null_space_from(cfg, q_home, start))
