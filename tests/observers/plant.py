"""A small synthetic plant for the observer tests (not part of the library).

True dynamics are the estimate model plus a known disturbance,
M̂(q) q̈ + Ŝ(q, q̇) q̇ + ĝ(q) = τ + τ_dist(t), integrated with RK4 in substeps under a
zero-order-hold torque; the observers see the exact model terms at the samples.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from phantom_ctrl.model.terms import DynamicsTerms, State

N = 3
DT = 1e-3
M0 = 1e-3
G0 = np.array([0.05, -0.03, 0.02])  # constant part of ĝ [N·m]


@dataclass(frozen=True)
class Plant:
    """n = 3 plant; ``inertia_coupling`` > 0 makes M̂(q) configuration dependent (non-diagonal).

    Attributes:
        gravity_amp: Amplitude of the configuration-dependent part of ĝ [N·m].
        coriolis: Scale of the velocity-product term Ŝq̇ [N·m·s²/rad²].
        inertia_coupling: ε in M̂(q) = M0 (I + ε u(q) u(q)ᵀ); 0 gives M̂ = M0·I.
    """

    gravity_amp: float = 2e-3
    coriolis: float = 1e-4
    inertia_coupling: float = 0.0

    def mass(self, q: np.ndarray) -> np.ndarray:
        if self.inertia_coupling == 0.0:  # the same values as below, without the u(q) terms
            return np.repeat((M0 * np.eye(N))[None], q.shape[0], axis=0)
        u = self._u(q)
        return M0 * (np.eye(N) + self.inertia_coupling * u[:, :, None] * u[:, None, :])

    @staticmethod
    def _u(q: np.ndarray) -> np.ndarray:
        return np.stack([np.cos(q[:, 1]), np.sin(q[:, 2]), np.cos(q[:, 0])], axis=1)

    @staticmethod
    def _du(q: np.ndarray) -> np.ndarray:
        du = np.zeros(q.shape + (N,))
        du[:, 1, 0], du[:, 2, 1], du[:, 0, 2] = -np.sin(q[:, 1]), np.cos(q[:, 2]), -np.sin(q[:, 0])
        return du

    def christoffel(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Christoffel Coriolis matrix of M̂(q) (zero for a constant M̂)."""
        u, du = self._u(q), self._du(q)  # du[b, k, i] = ∂u_i/∂q_k
        dM = (
            M0
            * self.inertia_coupling
            * (du[:, :, :, None] * u[:, None, None, :] + u[:, None, :, None] * du[:, :, None, :])
        )  # dM[b, k, i, j] = ∂M_ij/∂q_k
        gam = 0.5 * (
            np.einsum("bkij->bijk", dM) + np.einsum("bjik->bijk", dM) - np.einsum("bijk->bijk", dM)
        )
        return np.einsum("bijk,bk->bij", gam, v)

    def coriolis_torque(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        if self.inertia_coupling == 0.0:  # constant M̂: its Christoffel term is exactly zero
            prod = np.stack([v[:, 1] * v[:, 2], -v[:, 0] * v[:, 2], v[:, 0] * v[:, 1]], axis=1)
            return self.coriolis * prod
        return (self.christoffel(q, v) @ v[..., None])[..., 0]

    def gravity(self, q: np.ndarray) -> np.ndarray:
        return G0 + self.gravity_amp * np.sin(q + np.array([0.3, -0.2, 0.5]))

    def terms(self, q: np.ndarray, v: np.ndarray) -> DynamicsTerms:
        B = q.shape[0]
        C = self.christoffel(q, v) if self.inertia_coupling else None
        return DynamicsTerms(
            M=self.mass(q),
            Cv=self.coriolis_torque(q, v),
            g=self.gravity(q),
            J=np.zeros((B, 3, N)),
            Jdot_v=np.zeros((B, 3)),
            x=np.zeros((B, 3)),
            xdot=np.zeros((B, 3)),
            C=C,
        )

    def accel(self, q: np.ndarray, v: np.ndarray, force: np.ndarray) -> np.ndarray:
        rhs = force - self.coriolis_torque(q, v) - self.gravity(q)
        return np.linalg.solve(self.mass(q), rhs[..., None])[..., 0]

    def step(self, q, v, tau, dist: Callable[[float], np.ndarray], t: float, dt: float, sub=10):
        """Integrate one ZOH period with RK4 in ``sub`` substeps."""
        h = dt / sub
        for i in range(sub):
            s = t + i * h

            def f(qq, vv, ss):
                return vv, self.accel(qq, vv, tau + dist(ss))

            k1 = f(q, v, s)
            k2 = f(q + 0.5 * h * k1[0], v + 0.5 * h * k1[1], s + 0.5 * h)
            k3 = f(q + 0.5 * h * k2[0], v + 0.5 * h * k2[1], s + 0.5 * h)
            k4 = f(q + h * k3[0], v + h * k3[1], s + h)
            q = q + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
            v = v + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        return q, v

    def torque(self, t: float, q: np.ndarray, v: np.ndarray, amp: np.ndarray) -> np.ndarray:
        """Model-based PD tracking of q_d = amp·sin(2π·0.5 t) [N·m] (keeps the plant moving)."""
        w = 2 * np.pi * 0.5
        qd, vd, ad = amp * np.sin(w * t), amp * w * np.cos(w * t), -amp * w * w * np.sin(w * t)
        acc = ad + 400.0 * (qd - q) + 40.0 * (vd - v)
        tm = self.terms(q, v)
        return (tm.M @ acc[..., None])[..., 0] + tm.Cv + tm.g


def zero(_: float) -> np.ndarray:
    return np.zeros(N)


@dataclass(frozen=True)
class Run:
    """A plant run (read-only): samples k = 0..steps, the torque held over each period.

    The estimate is not fed back, so one run serves every observer that watches it.
    """

    plant: Plant
    dt: float
    q: np.ndarray  # (steps + 1, B, n) [rad]
    v: np.ndarray  # (steps + 1, B, n) [rad/s]
    tau: np.ndarray  # (steps, B, n) [N·m]

    @property
    def t(self) -> np.ndarray:
        return np.arange(self.q.shape[0]) * self.dt

    def head(self, steps: int) -> Run:
        """The first ``steps`` periods (what a run of that length gives)."""
        return Run(self.plant, self.dt, self.q[: steps + 1], self.v[: steps + 1],
                   self.tau[:steps])


def run_plant(plant: Plant, q0, v0, dist, steps: int, amp=None, dt=DT) -> Run:
    """Run the plant under the tracking torque (the arguments of :func:`simulate`)."""
    q, v = np.array(q0, float), np.array(v0, float)
    amp = np.zeros_like(q) if amp is None else amp
    qs, vs, taus = [q], [v], []
    for k in range(steps):
        t = k * dt
        tau = plant.torque(t, q, v, amp)
        q, v = plant.step(q, v, tau, dist, t, dt)
        qs.append(q)
        vs.append(v)
        taus.append(tau)
    arrays = [np.array(a) for a in (qs, vs, taus)]
    for a in arrays:
        a.setflags(write=False)
    return Run(plant, dt, *arrays)


def observe(observer, run: Run) -> np.ndarray:
    """The observer's estimates (steps + 1, B, n) along ``run``; est[0] = 0 at reset."""
    plant, dt = run.plant, run.dt
    observer.reset(State(0.0, run.q[0], run.v[0]), plant.terms(run.q[0], run.v[0]))
    est = [np.zeros_like(run.q[0])]
    for k in range(run.tau.shape[0]):
        t = k * dt
        q, v = run.q[k + 1], run.v[k + 1]
        est.append(np.array(observer.update(State(t + dt, q, v), run.tau[k], plant.terms(q, v),
                                            dt)))
    return np.array(est)


def simulate(observer, plant: Plant, q0, v0, dist, steps: int, amp=None, dt=DT):
    """Run the plant with the observer in the loop (estimate not fed back).

    Args:
        observer: Any Observer.
        plant: The plant.
        q0, v0: Initial state (B, n).
        dist: τ_dist(t) -> (B, n) or (n,) [N·m].
        steps: Number of control periods.
        amp: Trajectory amplitude (B, n) [rad]; None holds q0 with gravity compensation.
        dt: Control period [s].

    Returns:
        (t, est): times (steps + 1,) and estimates (steps + 1, B, n); est[0] = 0 at reset.
    """
    run = run_plant(plant, q0, v0, dist, steps, amp, dt)
    return run.t, observe(observer, run)
