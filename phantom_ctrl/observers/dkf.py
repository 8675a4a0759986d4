"""Disturbance Kalman filter (DKF) with a random-walk disturbance (docs/algorithms.md §3)."""

from __future__ import annotations

from collections import namedtuple
from typing import Any

import numpy as np

from phantom_ctrl.jit import njit
from phantom_ctrl.linalg import INTERNAL, block, inverse, matmul, matvec
from phantom_ctrl.model.terms import DynamicsTerms

from .acceleration import ModelAcceleration, run_input
from .base import CompiledObserver, register
from .conformance import frozen
from .gains import nonnegative_diagonal, positive_diagonal

__all__ = ["DisturbanceKalmanFilter", "DKFModel", "DKFState", "dkf_step", "dkf_transition",
           "dkf_update"]


# dkf_step's scratch: the innovation (vector row _E); the predicted covariance, F P (and S),
# the gain, I − K C, S⁻¹, the LU, F and Q of a varying M̂, the predicted state (matrices)
_E = 1
_PP, _T, _K, _IKC, _SINV, _LU, _F, _Q, _XP = 0, 1, 2, 3, 4, 5, 6, 7, 9

#: The DKF's frozen parameters: F and Q while M̂ is constant (:meth:`DisturbanceKalmanFilter
#: .model`), R = diag(r), r, q_p and wq = ω⁴h²r [(rad/s)² …].
DKFModel = namedtuple("DKFModel", "F Q R r qp wq")
#: One run's state: x = [q̇; τ̂] (2n) and its covariance P (2n, 2n).
DKFState = namedtuple("DKFState", "x P")


@njit(cache=True, _nrt=False, **INTERNAL)
def dkf_transition(Abar, M, qp, wq, dt, F, Q):  # pragma: no cover - compiled
    """F = [[I, hĀ], [0, I]] and Q = diag(q_p, M̂ diag(wq) M̂ᵀ) (2n, 2n) into ``F``, ``Q``."""
    n = M.shape[0]
    m2 = 2 * n
    for i in range(m2):
        for j in range(m2):
            F[i, j] = 1.0 if i == j else 0.0
            Q[i, j] = 0.0
    for i in range(n):
        Q[i, i] = qp[i]
        for j in range(n):
            F[i, n + j] = dt * Abar[i, j]
            s = 0.0
            for k in range(n):
                s += M[i, k] * wq[k] * M[j, k]
            Q[n + i, n + j] = s


@njit(cache=True)
def _transition_batch(Abar, M, qp, wq, dt):  # pragma: no cover - compiled
    K, n = M.shape[0], M.shape[1]
    F, Q = np.empty((K, 2 * n, 2 * n)), np.empty((K, 2 * n, 2 * n))
    for k in range(K):
        dkf_transition(Abar[k], M[k], qp, wq, dt, F[k], Q[k])
    return F, Q


@njit(cache=True, _nrt=False, **INTERNAL)
def dkf_step(model, run, inp, hat, ws, wm):  # pragma: no cover - compiled
    """One DKF period of one run on [q̇; τ_dist]: predict, gain, Joseph update; τ̂ = x[n:].

    ``model`` a :data:`DKFModel`; ``inp.const``: F, Q are the constant ``model.F``,
    ``model.Q``; otherwise they are formed here (:func:`dkf_transition`). ``run`` a
    :data:`DKFState`, updated in place; ``inp`` the period's
    :data:`~phantom_ctrl.observers.acceleration.ObserverInput`; ws: (2, n), wm: (10, 2n,
    2n + 1) scratch.
    """
    v, abar, dt, R, r, x, P = inp.v, inp.abar, inp.dt, model.R, model.r, run.x, run.P
    n = v.shape[0]
    m2 = 2 * n
    xp, e = wm[_XP][0, :m2], ws[_E]
    Pp, T, K = block(wm[_PP], m2, m2), block(wm[_T], m2, m2), block(wm[_K], m2, n)
    IKC = block(wm[_IKC], m2, m2)
    Sinv, scratch = block(wm[_SINV], n, n), wm[_LU]
    F, Q = model.F, model.Q
    if not inp.const:
        F, Q = block(wm[_F], m2, m2), block(wm[_Q], m2, m2)
        dkf_transition(inp.Abar, inp.M_new, model.qp, model.wq, dt, F, Q)
    matvec(F, x, xp)
    for i in range(n):
        xp[i] += dt * abar[i]
    matmul(F, P, T, False)
    matmul(T, F, Pp, True)
    for i in range(m2):
        for j in range(m2):
            Pp[i, j] += Q[i, j]
    S = block(wm[_T], n, n)  # T's memory (T is free until the Joseph update)
    for i in range(n):
        for j in range(n):
            S[i, j] = Pp[i, j] + R[i, j]
    inverse(S, Sinv, scratch)
    for j in range(m2):  # K = (S⁻¹ P_pred[:n, :])ᵀ, (2n, n)
        for i in range(n):
            s = 0.0
            for m in range(n):
                s += Sinv[i, m] * Pp[m, j]
            K[j, i] = s
    for i in range(n):
        e[i] = v[i] - xp[i]
    for i in range(m2):
        s = 0.0
        for j in range(n):
            s += K[i, j] * e[j]
        x[i] = xp[i] + s
    for i in range(m2):  # Joseph form P = (I − KC) P_pred (I − KC)ᵀ + K R Kᵀ
        for j in range(m2):
            IKC[i, j] = (1.0 if i == j else 0.0) - (K[i, j] if j < n else 0.0)
    matmul(IKC, Pp, T, False)
    matmul(T, IKC, P, True)
    for i in range(m2):
        for j in range(m2):
            s = 0.0
            for m in range(n):
                s += K[i, m] * r[m] * K[j, m]
            P[i, j] += s
    for i in range(m2):
        for j in range(i + 1, m2):
            P[i, j] = P[j, i] = 0.5 * (P[i, j] + P[j, i])
    for i in range(n):
        hat[i] = x[n + i]


@njit(cache=True)
def _update_batch(model, state, x, HAT):  # pragma: no cover - compiled
    n = HAT.shape[1]
    ws, wm = np.empty((2, n)), np.empty((10, 2 * n, 2 * n + 1))
    for b in range(HAT.shape[0]):
        dkf_step(model, DKFState(state.x[b], state.P[b]), run_input(x, b), HAT[b], ws, wm)


@njit(cache=True, _nrt=False, inline="always")
def dkf_update(row, ob, st, b, inp, ws, wm):  # pragma: no cover - compiled
    """The compiled loop's update of run b (estimate row ``row``)."""
    dkf_step(DKFModel(ob.dk_F, ob.dk_Q, ob.dk_R, ob.dk_r, ob.dk_qp, ob.dk_w),
             DKFState(st.dk_x[b], st.dk_P[b]), inp, st.hat[row, b], ws, wm)


@register("dkf")
class DisturbanceKalmanFilter(CompiledObserver):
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

    #: The compiled loop's form (:mod:`phantom_ctrl.sim.core.kernel_observers`).
    compiled_update = staticmethod(dkf_update)

    @staticmethod
    def compiled_absent(n: int) -> dict:
        """The loop's parameter names, with placeholder values of their shapes and types."""
        z, Z, Z2 = np.zeros(n), np.zeros((n, n)), np.zeros((2 * n, 2 * n))
        return dict(dk_F=Z2, dk_Q=Z2, dk_R=Z, dk_r=z, dk_qp=z, dk_w=z)

    def compiled_parameters(self, A0: np.ndarray, M0: np.ndarray, const: bool, dt: float) -> dict:
        """F, Q, R at the initial M̂ (used while it is constant), r, q_p and ω⁴h²r."""
        m = self.model(A0[0], M0[0], dt)
        return dict(dk_F=m.F, dk_Q=m.Q, dk_R=m.R, dk_r=m.r, dk_qp=m.qp, dk_w=m.wq)

    def model(self, A: np.ndarray, M: np.ndarray, dt: float) -> DKFModel:
        """The filter's parameters at dt [s] with F, Q at the constant M̂⁻¹ ``A``, M̂ ``M``."""
        F, Q, R = self.discrete_model(A, M, dt)
        return DKFModel(F, Q, R, np.asarray(self.r, dtype=float),
                        np.asarray(self.q_p, dtype=float),
                        np.asarray(self.omega**4 * dt**2 * self.r, dtype=float))

    @staticmethod
    def compiled_state(q: np.ndarray, v: np.ndarray, M0: np.ndarray, params: dict) -> dict:
        """Per-run state at t = 0: x_0 = [q̇_0; 0], P_0 = diag(r, 0)."""
        B, n = q.shape
        P = np.zeros((B, 2 * n, 2 * n))
        P[:, :n, :n] = np.diag(params["dk_r"])
        return dict(dk_x=np.concatenate([v, np.zeros_like(v)], axis=1), dk_P=P)

    def start(self, q: np.ndarray, v: np.ndarray, terms0: DynamicsTerms) -> None:
        """x_0 = [q̇_0; 0] with P_0 = diag(r, 0) for every run."""
        st = self.compiled_state(q, v, terms0.M, dict(dk_r=np.asarray(self.r, dtype=float)))
        self._state = DKFState(st["dk_x"], st["dk_P"])
        self._A_used: np.ndarray | None = None
        self._model: DKFModel | None = None

    def advance(self, x: Any, dt: float) -> np.ndarray:
        """One period of every run (F and Q once while M̂⁻¹ is one constant matrix)."""
        A = x.A_new
        const = x.const and (A.shape[0] == 1 or bool(np.all(A == A[0])))
        if self._model is None or (const and (dt != self._dt or self._A_used is not A)):
            self._model = self.model(x.Abar[0], self._acc.M[0], dt)
            self._A_used = A
        hat = np.empty((A.shape[0], self.n))
        _update_batch(self._model, self._state, x._replace(const=const), hat)
        return hat

    @property
    def covariance(self) -> np.ndarray:
        """Posterior covariance P of [q̇; τ_dist], (B, 2n, 2n) (read-only copy)."""
        return frozen(self._state.P)

    def discrete_model(
        self, A_bar: np.ndarray, M: np.ndarray, dt: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Transition F, process noise Q (…, 2n, 2n) and measurement noise R (n, n).

        Args:
            A_bar: Interval-average M̂⁻¹, (n, n) or (B, n, n) [1/(kg·m²)].
            M: M̂ at the latest sample, same shape [kg·m²].
            dt: Period [s].
        """
        n, lead = self.n, A_bar.shape[:-2]
        A2, M2 = (np.ascontiguousarray(np.reshape(a, (-1, n, n)), dtype=float) for a in (A_bar, M))
        F, Q = _transition_batch(A2, M2, np.asarray(self.q_p, dtype=float),
                                 np.asarray(self.omega**4 * dt**2 * self.r, dtype=float), dt)
        shape = lead + (2 * n, 2 * n)
        return F.reshape(shape), Q.reshape(shape), np.diag(self.r)
