"""Disturbance Kalman filter (DKF) with a random-walk disturbance (algorithms.md §3)."""

from __future__ import annotations

import numpy as np

from phantom_ctrl.model.terms import DynamicsTerms, State

from .acceleration import ModelAcceleration
from .base import register
from .conformance import check_reset, check_update, frozen
from .gains import nonnegative_diagonal, positive_diagonal

__all__ = ["DisturbanceKalmanFilter"]


@register("dkf")
class DisturbanceKalmanFilter:
    """Kalman filter on the velocity state x = [q̇; τ_dist] with a random-walk disturbance.

    Model (velocity form of Hu & Xiong's DKF; better conditioned than the momentum form)::

        q̈ = M̂⁻¹ (τ − Ŝq̇ − ĝ + τ_dist) + w_v,    τ̇_dist = w_d,    y = q̇ + v,  v ~ N(0, R)

    Discretised over one ZOH period (torque τ_{k-1} on [t_{k-1}, t_k)) with the trapezoidal
    averages ā_k, Ā_k of :mod:`.acceleration`: F = [[I, hĀ], [0, I]], x⁻ = [q̇ + h(ā + Ā τ̂);
    τ̂], P⁻ = F P Fᵀ + Q; gain K = P⁻Cᵀ(CP⁻Cᵀ + R)⁻¹ with C = [I 0]; Joseph-form update
    P = (I − KC)P⁻(I − KC)ᵀ + KRKᵀ, symmetrised. The estimate is the τ_dist block of x.

    The covariance is kept full, P (B, 2n, 2n), one per run, so the filter stays exact for a
    non-diagonal, configuration-dependent M̂ (for a diagonal M̂ it is n decoupled 2×2 filters).

    Tuning. With Q = diag(q_p I, Q_d) and q_p = 0 the steady-state error poles are a 2nd-order
    Butterworth pair at |s| = ω when, in momentum units, q_d/r_p = ω⁴h². The velocity
    measurement variance r relates to the momentum one by r_p = M̂ r M̂ᵀ (τ_dist keeps its
    units), hence Q_d = ω⁴h² M̂ diag(r) M̂ᵀ [(N·m)²], i.e. q_d,i = ω_i⁴ h² M̂_ii² r_i for a
    diagonal M̂ (recomputed when M̂ changes, so the bandwidth does not depend on M̂).
    d̂/d ≈ ω²/(s² + √2 ωs + ω²), whose −3 dB frequency is ω: the default ω = 96 rad/s matches
    the NDOB's −3 dB bandwidth of 95.8 rad/s (step overshoot ≈ 4 %). The noise level r only
    scales P; in a noise-free simulation it must still be > 0.

    Initialisation: x_0 = [q̇_0; 0], P_0 = diag(r, 0) (the velocity is known to the
    measurement accuracy, the disturbance is believed zero; the gain builds up within a few
    time constants).
    """

    def __init__(
        self,
        n: int,
        omega: float | np.ndarray = 96.0,
        r: float | np.ndarray = 1e-6,
        q_p: float | np.ndarray = 0.0,
    ):
        """Create the filter.

        Args:
            n: Number of joints.
            omega: Butterworth bandwidth ω [rad/s] per joint, > 0.
            r: Velocity measurement noise variance [(rad/s)²] per joint, > 0.
            q_p: Velocity process noise variance per step [(rad/s)²] per joint, >= 0.

        Raises:
            GainError: If a parameter is invalid.
        """
        self.n = n
        self.omega = positive_diagonal(omega, n, "omega")
        self.r = positive_diagonal(r, n, "r")
        self.q_p = nonnegative_diagonal(q_p, n, "q_p")
        self._acc = ModelAcceleration()
        self._batch: int | None = None

    def reset(self, state0: State, terms0: DynamicsTerms) -> None:
        """Start at x_0 = [q̇_0; 0] with P_0 = diag(r, 0) for every run."""
        self._batch = check_reset(state0, terms0, self.n)
        self._acc.reset(terms0)
        n = self.n
        self._x = np.concatenate([np.asarray(state0.v, dtype=float), np.zeros((self._batch, n))], 1)
        p0 = np.zeros((2 * n, 2 * n))
        p0[:n, :n] = np.diag(self.r)
        self._P = np.broadcast_to(p0, (self._batch, 2 * n, 2 * n)).copy()
        self._dt: float | None = None
        self._A_used: np.ndarray | None = None

    def update(
        self, state: State, tau_applied: np.ndarray, terms: DynamicsTerms, dt: float
    ) -> np.ndarray:
        """Advance one period and return τ̂_dist (B, n) [N·m] (read-only copy)."""
        tau = check_update(state, tau_applied, terms, dt, self._batch)
        n = self.n
        A_bar, a_bar, _ = self._acc.step(tau, terms)
        self._refresh(A_bar, dt)
        x_pred = self._x @ self._F.T if A_bar.ndim == 2 else (self._F @ self._x[..., None])[..., 0]
        x_pred[:, :n] += dt * a_bar
        P_pred = self._F @ self._P @ np.swapaxes(self._F, -1, -2) + self._Q
        S = P_pred[:, :n, :n] + self._R
        K = np.swapaxes(np.linalg.solve(S, P_pred[:, :n, :]), -1, -2)  # (B, 2n, n)
        self._x = x_pred + (K @ (state.v - x_pred[:, :n])[..., None])[..., 0]
        IKC = np.broadcast_to(np.eye(2 * n), P_pred.shape).copy()
        IKC[:, :, :n] -= K
        P = IKC @ P_pred @ np.swapaxes(IKC, -1, -2) + (K * self.r) @ np.swapaxes(K, -1, -2)
        self._P = 0.5 * (P + np.swapaxes(P, -1, -2))
        return frozen(self._x[:, n:])

    @property
    def covariance(self) -> np.ndarray:
        """Posterior covariance P of [q̇; τ_dist], (B, 2n, 2n) (read-only copy)."""
        return frozen(self._P)

    def _refresh(self, A_bar: np.ndarray, dt: float) -> None:
        """Rebuild F and Q when M̂ or dt changed."""
        if A_bar is self._A_used and dt == self._dt:
            return
        self._F, self._Q, self._R = self.discrete_model(A_bar, self._acc.M, dt)
        self._A_used, self._dt = A_bar, dt

    def discrete_model(
        self, A_bar: np.ndarray, M: np.ndarray, dt: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Transition F, process noise Q (…, 2n, 2n) and measurement noise R (n, n).

        Args:
            A_bar: Interval-average M̂⁻¹, (n, n) or (B, n, n) [1/(kg·m²)].
            M: M̂ at the latest sample, same shape [kg·m²].
            dt: Period [s].
        """
        n = self.n
        lead = A_bar.shape[:-2]
        F = np.broadcast_to(np.eye(2 * n), lead + (2 * n, 2 * n)).copy()
        F[..., :n, n:] = dt * A_bar
        Q = np.zeros(lead + (2 * n, 2 * n))
        Q[..., :n, :n] = np.diag(self.q_p)
        Q[..., n:, n:] = (M * (self.omega**4 * dt**2 * self.r)) @ np.swapaxes(M, -1, -2)
        return F, Q, np.diag(self.r)
