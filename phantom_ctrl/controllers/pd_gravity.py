"""Task-space PD control with gravity compensation, Eq. (4) of the paper."""

from __future__ import annotations

from collections import namedtuple
from typing import Any, Literal

import numpy as np
from pydantic import Field, model_validator

from phantom_ctrl.components import CONTROLLERS, Gain, Strict
from phantom_ctrl.controllers.base import TaskReference, compiled_law, run_law
from phantom_ctrl.controllers.gains import task_gain
from phantom_ctrl.controllers.scaled_gains import (
    DEFAULT_DAMPING_RATIO,
    DEFAULT_NATURAL_FREQUENCY,
    StartInertia,
    stiffness_from_frequency,
    task_section_gains,
)
from phantom_ctrl.jit import njit
from phantom_ctrl.linalg import INTERNAL, tmatvec
from phantom_ctrl.model.terms import DynamicsTerms, State

__all__ = ["PDGravityController", "PDGravityCfg", "PDGravityModel", "PDGravityData",
           "pd_gravity_step", "task_force"]


@njit(cache=True, _nrt=False, **INTERNAL)
def task_force(K, D, e, r, F):  # pragma: no cover - compiled
    """The task-space spring–damper F = K e + D r [N] into F (e, r: position, velocity error)."""
    for i in range(3):
        F[i] = (K[i, 0] * e[0] + K[i, 1] * e[1] + K[i, 2] * e[2]
                + D[i, 0] * r[0] + D[i, 1] * r[1] + D[i, 2] * r[2])


#: The PD + gravity law's parameters: task stiffness K [N/m] and damping D [N·s/m] (3, 3).
PDGravityModel = namedtuple("PDGravityModel", "K D")
#: Its scratch: the position and velocity errors and the task force (3,).
PDGravityData = namedtuple("PDGravityData", "e r F")


def _pd_gravity_data(model: PDGravityModel, n: int) -> PDGravityData:
    return PDGravityData(np.empty(3), np.empty(3), np.empty(3))


@compiled_law(PDGravityModel, _pd_gravity_data)
@njit(cache=True, _nrt=False)
def pd_gravity_step(model, data, inp, tau):  # pragma: no cover - compiled
    """Eq. (4) of one run into ``tau`` [N·m]: τ = Jᵀ[K(x_d − x) − D ẋ] + ĝ."""
    e, r = data.e, data.r
    for i in range(3):
        e[i] = inp.xr[i] - inp.x[i]
        r[i] = -inp.xdot[i]
    task_force(model.K, model.D, e, r, data.F)
    tmatvec(inp.J, data.F, tau)
    for i in range(tau.shape[0]):
        tau[i] += inp.g[i]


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

    def compiled_law(self, n: int) -> PDGravityModel:
        """The law's parameters (the compiled step's model)."""
        return PDGravityModel(self.K, self.D)

    def linear_gains(self, J: np.ndarray, M_hat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(K_q, D_q) = (Jᵀ K_m J, Jᵀ D_m J) (n, n): the law linearised at rest at J (3, n)."""
        return J.T @ self.K @ J, J.T @ self.D @ J

    def compute(self, state: State, reference: TaskReference, terms: DynamicsTerms) -> np.ndarray:
        """Commanded torque (B, n) [N·m]."""
        return run_law(self.compiled_law(terms.Cv.shape[1]), state, reference, terms,
                       inverse=False)  # (the law reads no M̂⁻¹)


class PDGravityCfg(Strict):
    """The ``controller:`` section of PD with gravity compensation (Eq. 4).

    Attributes:
        stiffness: K_m [N/m], scalar or per axis (7.5 on the PHANToM); null: ω_n² Λ(q0), the
            default on any other robot (:mod:`~phantom_ctrl.controllers.scaled_gains`).
        damping: D_m [N·s/m]; null = 2·√K_m for a given stiffness, 2ζω_n Λ(q0) for a derived
            one.
        natural_frequency: ω_n [rad/s] of the derived gains.
        damping_ratio: ζ [-] of the derived gains.
    """

    type: Literal["pd_gravity"] = "pd_gravity"
    stiffness: Gain | None = 7.5
    damping: Gain | None = None
    natural_frequency: float = Field(DEFAULT_NATURAL_FREQUENCY, gt=0)
    damping_ratio: float = Field(DEFAULT_DAMPING_RATIO, gt=0)

    @model_validator(mode="before")
    @classmethod
    def _derive(cls, raw: Any) -> Any:
        return stiffness_from_frequency(raw)


@CONTROLLERS.register(PDGravityCfg)
def _pd_gravity(cfg: PDGravityCfg, q_home: np.ndarray,
                start: StartInertia | None = None) -> PDGravityController:
    return PDGravityController(*task_section_gains(cfg, start))
