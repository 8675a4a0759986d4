"""Task-space PD control with gravity compensation, Eq. (4) of the paper."""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from numba import njit
from pydantic import Field, model_validator

from phantom_ctrl.components import CONTROLLERS, Gain, Strict
from phantom_ctrl.controllers.base import TaskReference
from phantom_ctrl.controllers.gains import task_gain
from phantom_ctrl.controllers.scaled_gains import (
    DEFAULT_DAMPING_RATIO,
    DEFAULT_NATURAL_FREQUENCY,
    StartInertia,
    stiffness_from_frequency,
    task_section_gains,
)
from phantom_ctrl.linalg import tmatvec
from phantom_ctrl.model.terms import DynamicsTerms, State

__all__ = ["PDGravityController", "PDGravityCfg", "pd_gravity_step", "task_force"]


@njit(cache=True, _nrt=False)
def task_force(K, D, e, r, F):  # pragma: no cover - compiled
    """The task-space spring–damper F = K e + D r [N] into F (e, r: position, velocity error)."""
    for i in range(3):
        F[i] = (K[i, 0] * e[0] + K[i, 1] * e[1] + K[i, 2] * e[2]
                + D[i, 0] * r[0] + D[i, 1] * r[1] + D[i, 2] * r[2])


@njit(cache=True, _nrt=False)
def pd_gravity_step(K, D, xr, x, xd, J, gh, tau, e, r, F):  # pragma: no cover - compiled
    """Eq. (4) of one run into ``tau`` [N·m]: τ = Jᵀ[K(x_d − x) − D ẋ] + ĝ; e, r, F: (3,)."""
    for i in range(3):
        e[i] = xr[i] - x[i]
        r[i] = -xd[i]
    task_force(K, D, e, r, F)
    tmatvec(J, F, tau)
    for i in range(tau.shape[0]):
        tau[i] += gh[i]


@njit(cache=True)
def _compute_batch(K, D, XR, X, XD, J, G):  # pragma: no cover - compiled
    B, n = G.shape
    tau, e, r, F = np.empty((B, n)), np.empty(3), np.empty(3), np.empty(3)
    for b in range(B):
        pd_gravity_step(K, D, XR[b], X[b], XD[b], J[b], G[b], tau[b], e, r, F)
    return tau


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
        c = np.ascontiguousarray
        B = terms.x.shape[0]
        return _compute_batch(self.K, self.D, c(np.broadcast_to(reference.x, (B, 3))),
                              c(terms.x), c(terms.xdot), c(terms.J), c(terms.g))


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
