"""The true plant: M q̈ + S q̇ + g + τ_fric = τ + τ_ext, integrated over one control period."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from phantom_ctrl.disturbances.base import Disturbance
from phantom_ctrl.errors import DivergenceError
from phantom_ctrl.model.robot import RobotModel
from phantom_ctrl.model.terms import DynamicsTerms
from phantom_ctrl.sim.core.plant_step import (
    ModelTerms,
    acceleration_batch,
    force_from_torque_batch,
    payload_torque_batch,
    semi_implicit_euler_batch,
)

__all__ = ["Plant", "PlantStep"]


@dataclass(frozen=True)
class PlantStep:
    """Ground truth at the start of a control period (B runs).

    Attributes:
        qdd: Joint acceleration [rad/s²].
        tau_fric: Friction torque of the plant [N·m].
        tau_external: Sum of the external disturbance torques [N·m].
        tau_internal: Sum of the internal (non-friction) disturbance torques [N·m].
        F_ext: Total external end-effector force in the task frame [N].
        F_contact: Contact (virtual-fixture) force in the task frame [N].
        nominal: Terms of the payload-free robot when the plant carries a rigid payload.
    """

    qdd: np.ndarray
    tau_fric: np.ndarray
    tau_external: np.ndarray
    tau_internal: np.ndarray
    F_ext: np.ndarray
    F_contact: np.ndarray
    nominal: DynamicsTerms | None = None


class Plant:
    """Integrates the true robot with friction and disturbances under a ZOH torque.

    Args:
        robot: The true robot (with a rigid payload attached, if any).
        friction: Object with ``torque(v) -> (B, n)`` [N·m], or None.
        disturbances: Disturbance sources (external or internal).
        nominal: The payload-free robot, or None when ``robot`` has no rigid payload.
        settings: The simulation settings (dt, substeps, integrator, divergence margin).
    """

    def __init__(
        self,
        robot: RobotModel,
        friction: Any,
        disturbances: Sequence[Disturbance],
        nominal: RobotModel | None,
        settings: Any,
    ):
        self.robot = robot
        self.friction = friction
        self.disturbances = tuple(disturbances)
        self.nominal = nominal
        self.dt = settings.dt
        self.substeps = settings.substeps
        self.rk4 = settings.integrator == "rk4"
        self.lower = robot.q_lower - settings.divergence_margin
        self.upper = robot.q_upper + settings.divergence_margin

    def terms(self, q: np.ndarray, v: np.ndarray) -> DynamicsTerms:
        """True terms at the states (B, n) (finite float64 arrays the engine produced)."""
        return self.robot.terms_unchecked(q, v)

    def nominal_terms(self, q: np.ndarray, v: np.ndarray, true: DynamicsTerms) -> DynamicsTerms:
        """Terms of the payload-free robot (the true terms when there is no rigid payload)."""
        return true if self.nominal is None else self.nominal.terms_unchecked(q, v)

    def _forces(self, t: float, q: np.ndarray, v: np.ndarray, terms: DynamicsTerms):
        if not self.disturbances:
            return None
        ext = np.zeros_like(q)
        internal = np.zeros_like(q)
        F_ext = np.zeros((q.shape[0], 3))
        F_contact = np.zeros((q.shape[0], 3))
        for d in self.disturbances:
            eff = d.apply(t, q, v, terms)
            if d.external:
                ext += eff.tau
                if eff.force_task is not None:
                    F_ext += eff.force_task
                    if eff.contact:
                        F_contact += eff.force_task
            else:
                internal += eff.tau
        return ext, internal, F_ext, F_contact

    def _accel(self, t: float, q: np.ndarray, v: np.ndarray, terms: DynamicsTerms, tau):
        """q̈ of the true plant and the parts (fric, forces or None) that produced it."""
        forces = self._forces(t, q, v, terms)
        zero = np.zeros_like(tau)
        ext, internal = (zero, zero) if forces is None else forces[:2]
        fric = None if self.friction is None else self.friction.torque(v)
        qdd = acceleration_batch(ModelTerms(terms.M, terms.Cv, terms.g), tau, ext, internal,
                                 zero if fric is None else fric)
        return qdd, (fric, forces)

    def advance(
        self,
        t: float,
        q: np.ndarray,
        v: np.ndarray,
        terms: DynamicsTerms,
        tau: np.ndarray,
        want_truth: bool = False,
        nominal: DynamicsTerms | None = None,
    ) -> tuple[np.ndarray, np.ndarray, PlantStep | None]:
        """Integrate one control period; return the new (q, v) and the ground truth at t.

        ``nominal`` are the payload-free terms at (q, v) if the caller has them already
        (:meth:`nominal_terms`); otherwise they are computed for the ground truth.
        """
        h = self.dt / self.substeps
        step = None
        for s in range(self.substeps):
            ts = t + s * h
            if s > 0:
                terms = self.robot.terms_unchecked(q, v)
            qdd, parts = self._accel(ts, q, v, terms, tau)
            if s == 0 and want_truth:
                step = self._truth(q, v, terms, qdd, parts, nominal)
            if self.rk4:
                q, v = self._rk4(ts, q, v, h, tau, qdd)
            else:
                q, v = semi_implicit_euler_batch(q, v, qdd, h)
        return q, v, step

    def _rk4(self, t, q, v, h, tau, a1):
        def f(tt, qq, vv):
            return self._accel(tt, qq, vv, self.robot.terms_unchecked(qq, vv), tau)[0]

        q2, v2 = q + 0.5 * h * v, v + 0.5 * h * a1
        a2 = f(t + 0.5 * h, q2, v2)
        q3, v3 = q + 0.5 * h * v2, v + 0.5 * h * a2
        a3 = f(t + 0.5 * h, q3, v3)
        q4, v4 = q + h * v3, v + h * a3
        a4 = f(t + h, q4, v4)
        q_new = q + h / 6.0 * (v + 2 * v2 + 2 * v3 + v4)
        v_new = v + h / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)
        return q_new, v_new

    def _truth(self, q, v, terms, qdd, parts, nominal=None) -> PlantStep:
        fric, forces = parts
        if fric is None:
            fric = np.zeros_like(q)
        if forces is None:
            ext, internal = np.zeros_like(q), np.zeros_like(q)
            F_ext, F_contact = np.zeros((q.shape[0], 3)), np.zeros((q.shape[0], 3))
        else:
            ext, internal, F_ext, F_contact = forces
        if self.nominal is None:
            nominal = None
        else:
            if nominal is None or nominal is terms:
                nominal = self.nominal.terms_unchecked(q, v)
            payload = payload_torque_batch(ModelTerms(terms.M, terms.Cv, terms.g),
                                           ModelTerms(nominal.M, nominal.Cv, nominal.g), qdd)
            ext = ext + payload
            F_ext = F_ext + force_from_torque_batch(np.ascontiguousarray(terms.J), payload)
        return PlantStep(qdd, fric, ext, internal, F_ext, F_contact, nominal)

    def check(self, q: np.ndarray, v: np.ndarray, t: float) -> None:
        """Raise DivergenceError on a NaN state or a joint far past its limit."""
        if ((q >= self.lower) & (q <= self.upper)).all() and np.isfinite(v).all():
            return  # the common case in one pass (NaN fails the comparisons)
        if not (np.isfinite(q).all() and np.isfinite(v).all()):
            raise DivergenceError.non_finite_state(t)
        bad = (q < self.lower) | (q > self.upper)
        if bad.any():
            b, i = np.argwhere(bad)[0]
            raise DivergenceError.past_limits(t, int(b), int(i), q[b, i],
                                              self.robot.q_lower[i], self.robot.q_upper[i])
