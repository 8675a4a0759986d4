"""Sliding-mode (super-twisting) momentum observer (SMO) on the generalized momentum."""

from __future__ import annotations

import math
from collections import namedtuple
from typing import Any

import numpy as np

from phantom_ctrl.errors import GainError
from phantom_ctrl.jit import njit
from phantom_ctrl.linalg import INTERNAL
from phantom_ctrl.model.terms import DynamicsTerms

from .acceleration import ModelAcceleration, momentum_residual, run_input
from .base import CompiledObserver, register
from .gains import nonnegative_diagonal, positive_diagonal

__all__ = ["SlidingModeMomentumObserver", "SMOModel", "SMOState", "linear_gains",
           "minus_3db_bandwidth", "smo_step", "smo_update"]


def minus_3db_bandwidth(K1: float | np.ndarray, K2: float | np.ndarray) -> np.ndarray:
    """−3 dB frequency of r/τ_dist = (K1 s + K2)/(s² + K1 s + K2) [rad/s].

    |H(jw)|² = 1/2 gives w⁴ − (K1² + 2K2) w² − K2² = 0, so
    w² = ½ [K1² + 2K2 + √((K1² + 2K2)² + 4K2²)].

    Args:
        K1: Proportional gain [1/s].
        K2: Integral gain [1/s²].
    """
    b = np.asarray(K1, dtype=float) ** 2 + 2.0 * np.asarray(K2, dtype=float)
    return np.sqrt(0.5 * (b + np.sqrt(b * b + 4.0 * np.asarray(K2, dtype=float) ** 2)))


def linear_gains(bandwidth: float, damping: float) -> tuple[float, float]:
    """(K1, K2) = (2ξω_n, ω_n²) whose filter has the −3 dB bandwidth ``bandwidth``.

    With K1 = 2ξω_n, K2 = ω_n² the bandwidth is w_b = ω_n c(ξ),
    c² = ½ [4ξ² + 2 + √((4ξ² + 2)² + 4)], so ω_n = w_b / c(ξ); c(1) = √(3 + √10) = 2.482.

    Args:
        bandwidth: −3 dB bandwidth w_b [rad/s], > 0.
        damping: Damping ratio ξ of s² + K1 s + K2, > 0.

    Returns:
        (K1 [1/s], K2 [1/s²]).

    Raises:
        GainError: If bandwidth or damping is not positive.
    """
    if not (bandwidth > 0.0 and damping > 0.0):
        raise GainError(f"bandwidth and damping must be > 0, got {bandwidth}, {damping}")
    b = 4.0 * damping**2 + 2.0
    omega_n = bandwidth / np.sqrt(0.5 * (b + np.sqrt(b * b + 4.0)))
    return float(2.0 * damping * omega_n), float(omega_n**2)


_X = 5  # the momentum residual's scratch vector row (free in the loop's observer scratch)

#: The SMO's gains per joint (K1 [1/s], K2 [1/s²], S1, S2; the class).
SMOModel = namedtuple("SMOModel", "K1 K2 S1 S2")
#: One run's state: M̂ and q̇ of the previous sample, P, P̂ and ζ.
SMOState = namedtuple("SMOState", "M v P Ph zeta")


@njit(cache=True, _nrt=False, **INTERNAL)
def smo_step(model, run, inp, hat, ws, wm):  # pragma: no cover - compiled
    """One SMO period of one run (the class docstring): P += h x, σ = P − P̂, τ̂ = r into ``hat``.

    ``model`` an :data:`SMOModel`, ``run`` an :data:`SMOState` (updated in place), ``inp`` the
    period's :data:`~phantom_ctrl.observers.acceleration.ObserverInput` (M̂, q̇, τ, n of both
    samples, dt read); x, the :func:`~phantom_ctrl.observers.acceleration.momentum_residual`,
    in the scratch row ``ws[_X]``.
    """
    x, dt = ws[_X], inp.dt
    K1, K2, S1, S2, P, Ph, zeta = model.K1, model.K2, model.S1, model.S2, run.P, run.Ph, run.zeta
    momentum_residual(inp, run.M, run.v, x)
    for i in range(x.shape[0]):
        P[i] = P[i] + dt * x[i]
        sigma = P[i] - Ph[i]
        sgn = 1.0 if sigma > 0.0 else (-1.0 if sigma < 0.0 else 0.0)
        r = zeta[i] + K1[i] * sigma + S1[i] * math.sqrt(abs(sigma)) * sgn
        Ph[i] = Ph[i] + dt * r
        zeta[i] = zeta[i] + dt * (K2[i] * sigma + S2[i] * sgn)
        hat[i] = r


@njit(cache=True)
def _update_batch(model, state, x, HAT):  # pragma: no cover - compiled
    ws, wm = np.empty((_X + 1, HAT.shape[1])), np.empty((0, 0, 0))
    for b in range(HAT.shape[0]):
        run = SMOState(state.M[b], state.v[b], state.P[b], state.Ph[b], state.zeta[b])
        smo_step(model, run, run_input(x, b), HAT[b], ws, wm)


@njit(cache=True, _nrt=False, inline="always")
def smo_update(row, ob, st, b, inp, ws, wm):  # pragma: no cover - compiled
    """The compiled loop's update of run b (estimate row ``row``)."""
    smo_step(SMOModel(ob.sm_K1, ob.sm_K2, ob.sm_S1, ob.sm_S2),
             SMOState(st.sm_M[b], st.sm_v[b], st.sm_P[b], st.sm_Ph[b], st.sm_z[b]), inp,
             st.hat[row, b], ws, wm)


@register("smo")
class SlidingModeMomentumObserver(CompiledObserver):
    """Super-twisting observer of the integrated momentum residual, τ̂_dist = r [N·m].

    Momentum residual (general, non-Christoffel form of the GMO): at update k, with the state
    at t_k, the torque τ_{k-1} held over [t_{k-1}, t_k) and n = Ŝq̇ + ĝ from the estimate terms,

        x_k = ½(M̂_k + M̂_{k-1})(q̇_k − q̇_{k-1})/h − τ_{k-1} + ½(n_k + n_{k-1})    [N·m]

    is the interval average of τ_dist, and P_k = P_{k-1} + h x_k (P_0 = 0) is its integral,
    the momentum not explained by the model [N·m·s]. The observer tracks P with P̂ and the
    super-twisting integral state ζ (P̂_0 = ζ_0 = 0, so τ̂_0 = 0), per joint:

        σ_k = P_k − P̂_{k-1}                                      [N·m·s]
        r_k = ζ_{k-1} + K1 σ_k + S1 √|σ_k| sign(σ_k)              [N·m]  (τ̂_dist = r_k)
        P̂_k = P̂_{k-1} + h r_k
        ζ_k = ζ_{k-1} + h (K2 σ_k + S2 sign(σ_k))                 [N·m]

    Gains (diagonal, per joint): K1 [1/s] > 0, K2 [1/s²] > 0, S1 [√(N·m/s)] >= 0 and
    S2 [N·m/s] >= 0. In continuous time σ̇ = τ_dist − ζ − K1σ − S1√|σ|sign σ and
    ζ̇ = K2σ + S2 sign σ: a linear PI part plus the super-twisting algorithm (STA). With
    z = τ_dist − ζ the STA part is Levant's, σ̇ = −S1√|σ|sign σ + z, ż = τ̇_dist − S2 sign σ,
    which reaches σ = σ̇ = 0 (so r = τ_dist) in finite time for |τ̇_dist| ≤ L when, e.g.,
    S2 = 1.1 L, S1 = 1.5 √L. The explicit discretisation then chatters with an amplitude of
    order S2·h in τ̂, and for small σ the √|σ| term dominates K1σ, so the sliding terms also
    react to the O(1e-10) N·m model-integration residuals.

    Linear part (S1 = S2 = 0): r/τ_dist = (K1 s + K2)/(s² + K1 s + K2) and the error
    e = τ_dist − r obeys e/τ_dist = s²/(s² + K1 s + K2) (zero steady-state error for ramps).
    The discrete recursion, for the deviations of [P − P̂; ζ] from their equilibrium, has the
    error map A = [[1 − hK1, −h], [hK2, 1]] (see :meth:`discrete_model`) with characteristic
    polynomial z² − (2 − hK1) z + 1 − hK1 + h²K2; it is stable iff hK2 < K1 < 2/h + hK2/2
    (checked from the eigenvalues at every new dt, GainError otherwise). In z,
    r/x = h z [K1(z − 1) + hK2] / (z² − (2 − hK1) z + 1 − hK1 + h²K2), DC gain 1. As σ → 0
    means P̂_{k-1} → P_k, P̂ is a one-step-ahead estimate: for a ramp τ̂_k → x_{k+1}, i.e. it
    leads τ_dist(t_k) by h/2.

    Defaults. The zero at −K2/K1 widens the bandwidth and makes the step response overshoot.
    Critical damping, K1 = 2ω, K2 = ω², would meet the NDOB's −3 dB bandwidth of 95.8 rad/s at
    ω = 95.8/√(3 + √10) = 38.59 rad/s (K1 = 77.18 s⁻¹, K2 = 1489 s⁻²), but its step response
    overshoots by e⁻² = 13.5 % and is still 5 % off after 10 NDOB time constants (10.4 ms
    each). The defaults use the damping ratio ξ = 6 instead (:func:`linear_gains`):
    ω_n = 7.928 rad/s, K1 = 95.14 s⁻¹, K2 = 62.86 s⁻², −3 dB bandwidth 95.8 rad/s, poles at
    −94.5 and −0.665 s⁻¹, step overshoot 0.66 %. The sliding gains default to S1 = S2 = 0: already
    S1 = 1e-3, S2 = 1e-6 lift a disturbance-free run above 1e-9 N·m, and gains that matter
    for 0.01 N·m disturbances chatter at S2·h ~ 1e-5 N·m.
    """

    DEFAULT_DAMPING = 6.0

    def __init__(
        self,
        n: int,
        K1: float | np.ndarray = 95.14,
        K2: float | np.ndarray = 62.86,
        S1: float | np.ndarray = 0.0,
        S2: float | np.ndarray = 0.0,
    ):
        """Create the observer.

        Args:
            n: Number of joints.
            K1: Linear proportional gain [1/s]: scalar, (n,) or diagonal (n, n), > 0.
            K2: Linear integral gain [1/s²]: scalar, (n,) or diagonal (n, n), > 0.
            S1: Super-twisting gain of √|σ| sign σ [√(N·m/s)], >= 0.
            S2: Super-twisting gain of the integrated sign σ [N·m/s], >= 0.

        Raises:
            GainError: If a gain is invalid.
        """
        self.n = n
        self.K1 = positive_diagonal(K1, n, "K1")
        self.K2 = positive_diagonal(K2, n, "K2")
        self.S1 = nonnegative_diagonal(S1, n, "S1")
        self.S2 = nonnegative_diagonal(S2, n, "S2")
        self._acc = ModelAcceleration()
        self._batch: int | None = None

    #: The compiled loop's form (:mod:`phantom_ctrl.sim.core.kernel_observers`).
    compiled_update = staticmethod(smo_update)

    @staticmethod
    def compiled_absent(n: int) -> dict:
        """The loop's parameter names, with placeholder values of their shapes and types."""
        z = np.zeros(n)
        return dict(sm_K1=z, sm_K2=z, sm_S1=z, sm_S2=z)

    def compiled_parameters(self, A0: np.ndarray, M0: np.ndarray, const: bool, dt: float) -> dict:
        """The four gains (GainError if the linear part is unstable at dt)."""
        self.discrete_model(dt)
        return dict(sm_K1=self.K1, sm_K2=self.K2, sm_S1=self.S1, sm_S2=self.S2)

    @staticmethod
    def compiled_state(q: np.ndarray, v: np.ndarray, M0: np.ndarray, params: dict) -> dict:
        """Per-run state at t = 0: P = P̂ = ζ = 0, the previous velocity and M̂."""
        z = np.zeros_like(q)
        return dict(sm_v=v.copy(), sm_M=M0.copy(), sm_P=z, sm_Ph=z.copy(), sm_z=z.copy())

    def start(self, q: np.ndarray, v: np.ndarray, terms0: DynamicsTerms) -> None:
        """P = P̂ = ζ = 0, so τ̂_0 = 0."""
        M0 = np.ascontiguousarray(np.broadcast_to(terms0.M, (q.shape[0], self.n, self.n)),
                                  dtype=float)
        st = self.compiled_state(q, v, M0, {})
        self._state = SMOState(st["sm_M"], st["sm_v"], st["sm_P"], st["sm_Ph"], st["sm_z"])
        self._model = SMOModel(self.K1, self.K2, self.S1, self.S2)

    def advance(self, x: Any, dt: float) -> np.ndarray:
        """One period of every run (GainError if the linear part is unstable at a new dt)."""
        if dt != self._dt:
            self.discrete_model(dt)
        hat = np.empty_like(self._state.P)
        _update_batch(self._model, self._state, x, hat)
        return hat

    def discrete_model(self, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Per-joint discrete linear part (S1 = S2 = 0) at dt [s] as a state-space model.

        With the state s_k = [P_k − P̂_k; ζ_k] and the input x_k [N·m]:
        s_k = A s_{k-1} + b x_k and r_k = c s_{k-1} + d x_k, where
        A = [[1 − hK1, −h], [hK2, 1]], b = [(1 − hK1) h, h²K2], c = [K1, 1], d = hK1.

        Returns:
            (A (n, 2, 2), b (n, 2), c (n, 2), d (n,)).

        Raises:
            GainError: If A has an eigenvalue on or outside the unit circle.
        """
        h, k1, k2 = dt, self.K1, self.K2
        A = np.empty((self.n, 2, 2))
        A[:, 0, 0], A[:, 0, 1] = 1.0 - h * k1, -h
        A[:, 1, 0], A[:, 1, 1] = h * k2, 1.0
        rho = np.max(np.abs(np.linalg.eigvals(A)), axis=-1)
        if np.any(rho >= 1.0):
            j = int(np.argmax(rho))
            raise GainError(
                f"K1, K2: the discrete linear part is unstable at dt = {dt:.3g} s (joint {j}: "
                f"spectral radius {rho[j]:.3g}, K1·dt = {h * k1[j]:.3g}, K2·dt² = "
                f"{h * h * k2[j]:.3g}); needs dt·K2 < K1 < 2/dt + dt·K2/2"
            )
        b = np.stack([(1.0 - h * k1) * h, h * h * k2], axis=-1)
        c = np.stack([k1, np.ones(self.n)], axis=-1)
        return A, b, c, h * k1
