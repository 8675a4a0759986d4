"""Operational-space control (Khatib): the task dynamics decoupled by the task inertia Λ(q).

    τ = Jᵀ Λ(q) (ẍ_d − J̇ q̇ + K_d ė + K_p e) + Ŝ q̇ + ĝ  (+ τ_null),
    Λ = (J M̂⁻¹ Jᵀ + μ I)⁻¹,   e = x_d − x,   ė = ẋ_d − ẋ,

on the estimate model (M̂, Ŝ q̇, ĝ). With the true model and μ = 0 the end effector obeys
ë + K_d ė + K_p e = 0 whatever the arm's inertia: K_p [1/s²] and K_d [1/s] are per unit of
task mass, so the same gains suit the PHANToM and the Panda (by default K_p = ω_n²,
K_d = 2ζω_n). Unlike the impedance law of Eq. (3) the task force is shaped by Λ(q), not by
a constant K_m, and no J⁻¹ is formed.

**Singularities.** Near a singular J, J M̂⁻¹ Jᵀ loses rank and Λ blows up; μ = λ² tr(M̂⁻¹)/n
[1/kg] (λ = ``singular_damping`` [m], as the null-space projector's) bounds it. Default: λ = 0
(the exact Λ) for a square J (3 joints), 1e-2 m otherwise.

**Redundant arms.** The 3-row task leaves n − 3 joint directions free; the null-space posture
term of :mod:`~phantom_ctrl.controllers.null_space` (dynamically consistent projector: no
end-effector acceleration) holds them. Its gains are derived from the robot at its start
posture by default (none on a 3-joint arm).

The law is one compiled step (:func:`operational_space_step`), called by the NumPy engine for
every run of a batch and by the compiled loop for any robot (the contract of
:mod:`phantom_ctrl.controllers.base`).
"""

from __future__ import annotations

from collections import namedtuple
from typing import Any, Literal

import numpy as np
from pydantic import Field, model_validator

from phantom_ctrl.components import CONTROLLERS, Gain, Strict
from phantom_ctrl.controllers.base import TaskLaw, compiled_law
from phantom_ctrl.controllers.jacobian import singular_damping
from phantom_ctrl.controllers.null_space import (
    NullSpaceCfg,
    joint_gains_with,
    null_space_data,
    null_space_from,
    null_space_step,
    task_mobility,
)
from phantom_ctrl.controllers.pd_gravity import task_force
from phantom_ctrl.controllers.scaled_gains import (
    DEFAULT_DAMPING_RATIO,
    DEFAULT_NATURAL_FREQUENCY,
    StartInertia,
)
from phantom_ctrl.jit import njit
from phantom_ctrl.linalg import solve, tmatvec

__all__ = ["OperationalSpaceController", "OperationalSpaceCfg", "OperationalSpaceModel",
           "OperationalSpaceData", "operational_space_step"]

#: The law's parameters: K_p [1/s²] and K_d [1/s] (3, 3), λ [m] of Λ's damping (0: exact),
#: and its null-space term (a NullSpaceModel, or None).
OperationalSpaceModel = namedtuple("OperationalSpaceModel", "Kp Kd lam null")
#: Its scratch: position and velocity errors, the commanded task acceleration a and the task
#: force F = Λ a (3,), J M̂⁻¹ (3, n), Λ⁻¹ (3, 3) and its LU (3, 7), the null-space term's.
OperationalSpaceData = namedtuple("OperationalSpaceData", "e r a F X mobility lu3 null")


def _data(model: OperationalSpaceModel, n: int) -> OperationalSpaceData:
    e = np.empty
    return OperationalSpaceData(e(3), e(3), e(3), e(3), e((3, n)), e((3, 3)), e((3, 7)),
                                None if model.null is None else null_space_data(n))


@compiled_law(OperationalSpaceModel, _data)
@njit(cache=True, _nrt=False)
def operational_space_step(model, data, inp, tau):  # pragma: no cover - compiled
    """τ = Jᵀ Λ (ẍ_d − J̇q̇ + K_d ė + K_p e) + Ŝq̇ + ĝ (+ τ_null) of one run into ``tau`` [N·m].

    ``model`` an :data:`OperationalSpaceModel`, ``data`` its :data:`OperationalSpaceData`,
    ``inp`` a :data:`~phantom_ctrl.controllers.base.ControlInput` (M̂⁻¹ is ``inp.A``).
    """
    e, r, a = data.e, data.r, data.a
    for i in range(3):
        e[i] = inp.xr[i] - inp.x[i]
        r[i] = inp.xdr[i] - inp.xdot[i]
    task_force(model.Kp, model.Kd, e, r, a)  # K_p e + K_d ė [m/s²]
    for i in range(3):
        a[i] += inp.xddr[i] - inp.Jdot_v[i]
    task_mobility(inp.J, inp.A, model.lam * model.lam, data.X, data.mobility)  # Λ⁻¹ [1/kg]
    solve(data.mobility, a, data.F, data.lu3)  # F = Λ a [N]
    tmatvec(inp.J, data.F, tau)
    for i in range(tau.shape[0]):
        tau[i] += inp.Cv[i] + inp.g[i]
    null_space_step(model.null, data.null, inp.J, inp.A, inp.q, inp.v, inp.home, tau)


class OperationalSpaceController(TaskLaw):
    """Operational-space law on the estimate model (the module docstring), any number of joints.

    Args:
        stiffness: K_p, scalar, (3,) diagonal or (3, 3) [1/s²] (per unit task mass); kept as
            ``K`` (the section's ``stiffness``).
        damping: K_d [1/s]; None gives 2·√K_p (critical damping of each axis); kept as ``D``.
        singular_damping: λ [m] of Λ's damping; None: 0 for a square J, 1e-2 m otherwise.
        null_space: Null-space posture term for redundant arms, or None.

    Raises:
        GainError: On invalid gains or a negative λ.
    """

    #: The step reads M̂⁻¹ (Λ = (J M̂⁻¹ Jᵀ)⁻¹): the loop inverts a varying M̂ every period.
    uses_inverse_inertia = True

    default_stiffness = DEFAULT_NATURAL_FREQUENCY**2  # [1/s²]

    def compiled_law(self, n: int) -> OperationalSpaceModel:
        """The law's parameters for n joints (the compiled step's model)."""
        return OperationalSpaceModel(*self.law_parts(n))

    def linear_gains(self, J: np.ndarray, M_hat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(K_q, D_q) = (Jᵀ Λ K_p J, Jᵀ Λ K_d J) (+ the null-space term's), (n, n).

        The law linearised at rest about a posture with Jacobian J (3, n) [m/rad], Λ from the
        estimate's M̂ (n, n) [kg·m²] there, damped as the step damps it.
        """
        n = J.shape[1]
        A = np.linalg.inv(M_hat)
        lam = singular_damping(self.singular_damping, n)
        Lam = np.linalg.inv(J @ A @ J.T + lam * lam * np.trace(A) / n * np.eye(3))
        return joint_gains_with(self.null_space, J.T @ Lam @ self.K @ J,
                                J.T @ Lam @ self.D @ J, J, M_hat)


class OperationalSpaceCfg(Strict):
    """The ``controller:`` section of the operational-space law (``type: operational_space``).

    Attributes:
        stiffness: K_p [1/s²] per unit task mass, scalar or per axis; null: ω_n².
        damping: K_d [1/s]; null: 2·√K_p for a given stiffness, 2ζω_n for a derived one.
        natural_frequency: ω_n [rad/s] of the derived gains (task and null space).
        damping_ratio: ζ [-] of the derived gains.
        singular_damping: λ [m] of Λ's damping (null: exact for a square J, 1e-2 m otherwise).
        null_space: The posture term of a redundant arm; the default derives its gains from the
            robot at the start posture (no term on a 3-joint arm); null: no term.
    """

    type: Literal["operational_space"]
    stiffness: Gain | None = None
    damping: Gain | None = None
    natural_frequency: float = Field(DEFAULT_NATURAL_FREQUENCY, gt=0)
    damping_ratio: float = Field(DEFAULT_DAMPING_RATIO, gt=0)
    singular_damping: float | None = Field(None, ge=0)
    null_space: NullSpaceCfg | None = NullSpaceCfg(stiffness=None, damping=None)

    @model_validator(mode="after")
    def _positive(self) -> OperationalSpaceCfg:
        for name in ("stiffness", "damping"):
            value = getattr(self, name)
            if value is not None and np.any(np.asarray(value, dtype=float) <= 0):
                raise ValueError(f"{name} must be > 0 (K_p [1/s²], K_d [1/s]), got {value}")
        return self


def _gains(cfg: OperationalSpaceCfg) -> tuple[Any, Any]:
    w, zeta = cfg.natural_frequency, cfg.damping_ratio
    if cfg.stiffness is None:
        return w * w, (2.0 * zeta * w if cfg.damping is None else np.asarray(cfg.damping))
    return np.asarray(cfg.stiffness), None if cfg.damping is None else np.asarray(cfg.damping)


@CONTROLLERS.register(OperationalSpaceCfg)
def _operational_space(cfg: OperationalSpaceCfg, q_home: np.ndarray,
                       start: StartInertia | None = None) -> OperationalSpaceController:
    Kp, Kd = _gains(cfg)
    return OperationalSpaceController(Kp, Kd, cfg.singular_damping,
                                      null_space_from(cfg, q_home, start))
