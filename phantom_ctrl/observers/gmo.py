"""Generalized momentum observer (GMO) of De Luca and Mattone (docs/algorithms.md §1)."""

from __future__ import annotations

from collections import namedtuple
from typing import Any

import numpy as np

from phantom_ctrl.errors import ConfigError, GainError
from phantom_ctrl.jit import njit
from phantom_ctrl.linalg import INTERNAL
from phantom_ctrl.model.terms import DynamicsTerms, State

from .acceleration import ModelAcceleration, momentum_residual, run_input
from .base import CompiledObserver, register
from .conformance import check_update, frozen, matvec
from .gains import positive_diagonal

__all__ = ["GeneralizedMomentumObserver", "GMOState", "gmo_step", "gmo_update"]


_X = 5  # the momentum residual's scratch vector row (free in the loop's observer scratch)

#: One run's state of the general form: M̂ and q̇ of the previous sample (r is the estimate).
GMOState = namedtuple("GMOState", "M v")


@njit(cache=True, _nrt=False, **INTERNAL)
def gmo_step(a, run, inp, hat, ws, wm):  # pragma: no cover - compiled
    """One GMO period of one run (general form): r = a r + (1 − a) x, τ̂ = r in ``hat``.

    ``a`` the discrete pole per joint (the GMO's model), ``run`` a :data:`GMOState` (becomes
    the new sample's), ``inp`` the period's
    :data:`~phantom_ctrl.observers.acceleration.ObserverInput`; x, the
    :func:`~phantom_ctrl.observers.acceleration.momentum_residual`, in the scratch row
    ``ws[_X]``.
    """
    x = ws[_X]
    momentum_residual(inp, run.M, run.v, x)
    for i in range(x.shape[0]):
        hat[i] = a[i] * hat[i] + (1.0 - a[i]) * x[i]


@njit(cache=True)
def _update_batch(a, state, x, HAT):  # pragma: no cover - compiled
    ws, wm = np.empty((_X + 1, HAT.shape[1])), np.empty((0, 0, 0))
    for b in range(HAT.shape[0]):
        gmo_step(a, GMOState(state.M[b], state.v[b]), run_input(x, b), HAT[b], ws, wm)


@njit(cache=True, _nrt=False, inline="always")
def gmo_update(row, ob, st, b, inp, ws, wm):  # pragma: no cover - compiled
    """The compiled loop's update of run b (estimate row ``row``)."""
    gmo_step(ob.gm_a, GMOState(st.gm_M[b], st.gm_v[b]), inp, st.hat[row, b], ws, wm)


@register("gmo")
class GeneralizedMomentumObserver(CompiledObserver):
    """Momentum-residual observer r → τ_dist with the first-order dynamics ṙ = K_O (τ_dist − r).

    With p̂ = M̂ q̇ the model gives dp̂/dt = τ + τ_dist − Ŝq̇ − ĝ + dM̂/dt q̇, so the residual

        r(t) = K_O [p̂(t) − p̂(0) − ∫ (τ + Ĉᵀq̇ − ĝ + r) ds]          (Christoffel form)
        r(t) = K_O [p̂(t) − p̂(0) − ∫ (τ − Ŝq̇ − ĝ + dM̂/dt q̇ + r) ds]  (general form)

    needs neither q̈ nor M̂⁻¹. The Christoffel form is valid only if Ŝ = Ĉ is the Christoffel
    Coriolis matrix of M̂ (dM̂/dt = Ĉ + Ĉᵀ); it is used when ``christoffel=True`` and the
    terms carry ``C``, else the general form (always valid) is used.

    Discrete update at t_k with the torque τ_{k-1} held over [t_{k-1}, t_k):
    x_k = Δp̂/h − ū_k is the interval average of τ_dist, with trapezoidal state terms:

    * Christoffel: x_k = (M̂_k q̇_k − M̂_{k-1} q̇_{k-1})/h − τ_{k-1} − ½[(Ĉᵀq̇ − ĝ)_k + (Ĉᵀq̇ − ĝ)_{k-1}]
    * general: dM̂/dt q̇ is the finite difference (M̂_k − M̂_{k-1})/h times the mean velocity,
      which with Δp̂ leaves x_k = ½(M̂_k + M̂_{k-1})(q̇_k − q̇_{k-1})/h − τ_{k-1} + n̄_k,
      n̄_k = ½[(Ŝq̇ + ĝ)_k + (Ŝq̇ + ĝ)_{k-1}].

    Then r_k = a r_{k-1} + (1 − a) x_k with a = e^{−K_O h} (form ``"B"``, exact first-order
    filter, stable for any K_O > 0) or a = 1 − K_O h (form ``"A"``, Euler of the integral form,
    stable for K_O h < 2, checked at the first update). r_0 = 0.

    Default K_O = 95.8 s⁻¹ per joint: the −3 dB bandwidth is 95.8 rad/s, matching the NDOB's
    (for a constant M̂ and K_O = L it is the NDOB's filter; form A equals the explicit NDOB).
    """

    def __init__(
        self,
        n: int,
        K_O: float | np.ndarray = 95.8,
        form: str = "B",
        christoffel: bool = False,
    ):
        """Create the observer.

        Args:
            n: Number of joints.
            K_O: Observer gain [1/s]: scalar, (n,) or diagonal (n, n), every entry > 0.
            form: ``"B"`` (exact first-order filter) or ``"A"`` (Euler).
            christoffel: The estimate model's (M̂, Ŝ) pair is Christoffel-consistent, so the
                Ĉᵀq̇ form may be used when ``terms.C`` is given.

        Raises:
            GainError: If K_O is invalid.
            ConfigError: If ``form`` is unknown.
        """
        if form not in ("A", "B"):
            raise ConfigError(f"form must be 'A' or 'B', got {form!r}")
        self.n = n
        self.form = form
        self.christoffel = christoffel
        self.K_O = positive_diagonal(K_O, n, "K_O")
        self._acc = ModelAcceleration()
        self._use_c = False  # (the Christoffel form is chosen at reset)
        self._batch: int | None = None

    #: The compiled loop's form (general form only; the Christoffel form runs on NumPy).
    compiled_update = staticmethod(gmo_update)

    @property
    def not_compiled(self) -> str | None:
        """Why the compiled loop cannot run this observer, or None (it can)."""
        return "the Christoffel form runs in Python" if self.christoffel else None

    @staticmethod
    def compiled_absent(n: int) -> dict:
        """The loop's parameter names, with placeholder values of their shapes and types."""
        return dict(gm_a=np.zeros(n))

    def compiled_parameters(self, A0: np.ndarray, M0: np.ndarray, const: bool, dt: float) -> dict:
        """The discrete pole a per joint (GainError if form A is unstable at dt)."""
        return dict(gm_a=self.discrete_pole(dt))

    @staticmethod
    def compiled_state(q: np.ndarray, v: np.ndarray, M0: np.ndarray, params: dict) -> dict:
        """Per-run state at t = 0: the previous velocity and M̂."""
        return dict(gm_v=v.copy(), gm_M=M0.copy())

    def start(self, q: np.ndarray, v: np.ndarray, terms0: DynamicsTerms) -> None:
        """r_0 = 0 and p̂_0 = M̂_0 q̇_0."""
        self._use_c = self.christoffel and terms0.C is not None
        self._M = np.array(np.broadcast_to(terms0.M, (q.shape[0], self.n, self.n)), dtype=float)
        self._v = v.copy()
        self._w = self._state_terms(terms0, self._v)
        self._r = np.zeros_like(self._v)

    def advance(self, x: Any, dt: float) -> np.ndarray:
        """One period of every run in the general form (compiled)."""
        if dt != self._dt:
            self._set_pole(dt)
        _update_batch(self._a, GMOState(self._M, self._v), x, self._r)
        return self._r

    def update(
        self, state: State, tau_applied: np.ndarray, terms: DynamicsTerms, dt: float
    ) -> np.ndarray:
        """Advance one period and return τ̂_dist = r (B, n) [N·m] (read-only copy)."""
        if not self._use_c:
            return super().update(state, tau_applied, terms, dt)
        # the Christoffel form, on NumPy (not compiled)
        tau = check_update(state, tau_applied, terms, dt, self._batch)
        if dt != self._dt:
            self._set_pole(dt)
        M, v = terms.M, state.v
        w = self._state_terms(terms, v)
        dp = matvec(M, v) - matvec(self._M, self._v)
        x = dp / dt - tau - 0.5 * (w + self._w)
        self._r = self._a * self._r + (1.0 - self._a) * x
        self._M, self._v, self._w = M.copy(), v.copy(), w
        return frozen(self._r)

    def _state_terms(self, terms: DynamicsTerms, v: np.ndarray) -> np.ndarray:
        """Ĉᵀq̇ − ĝ (Christoffel form) or n = Ŝq̇ + ĝ (general form), (B, n) [N·m]."""
        if not self._use_c:
            return terms.Cv + terms.g
        if terms.C is None:
            raise ConfigError("gmo: terms.C vanished after reset (Christoffel form)")
        return matvec(np.swapaxes(terms.C, -1, -2), v) - terms.g

    def discrete_pole(self, dt: float) -> np.ndarray:
        """The per-joint discrete pole a (n,) of r_k = a r_{k-1} + (1 − a) x_k at dt [s].

        Raises:
            GainError: If form A is unstable at dt (K_O·dt ≥ 2).
        """
        kh = self.K_O * dt
        if self.form == "A" and np.any(kh >= 2.0):
            raise GainError(f"K_O: form A is unstable, K_O·dt = {kh.max():.3g} (needs < 2)")
        return np.exp(-kh) if self.form == "B" else 1.0 - kh

    def _set_pole(self, dt: float) -> None:
        """Set the per-joint discrete pole a for the period dt [s]."""
        self._a = self.discrete_pole(dt)
        self._dt = dt
