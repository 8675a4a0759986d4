"""Linear extended state observers (ESO), velocity- and position-based (docs/algorithms.md §2)."""

from __future__ import annotations

from collections import namedtuple
from typing import Any

import numpy as np

from phantom_ctrl.jit import njit
from phantom_ctrl.linalg import INTERNAL, matvec
from phantom_ctrl.model.terms import DynamicsTerms

from .acceleration import ModelAcceleration, run_input
from .base import CompiledObserver, register
from .gains import positive_diagonal

__all__ = ["ExtendedStateObserver", "PositionExtendedStateObserver", "ESOModel", "eso_step",
           "eso_update", "eso_position_update"]


_X = 0  # the update's scratch vector row (free in the loop's observer scratch)

#: The ESO's frozen parameters at the period: Φ, Γ (order × order, order) and the gains L
#: (n, order).
ESOModel = namedtuple("ESOModel", "Phi Gamma gain")


@njit(cache=True, _nrt=False, **INTERNAL)
def eso_step(model, z, meas, inp, hat, f):  # pragma: no cover - compiled
    """One ESO period of one run (order 2: measures q̇; 3: measures q), τ̂ = M̂ f̂ into ``hat``.

    z̄ = Φ z + Γ ā per joint (the position row of order 3 less h²/12 δ), z = z̄ + L (y − z̄_1),
    ``model`` an :data:`ESOModel`, y = ``meas``; ``z`` (n, order) is updated in place;
    ``inp`` the period's :data:`~phantom_ctrl.observers.acceleration.ObserverInput` (ā, δ,
    M̂, dt read); f: (n,) scratch.
    """
    Phi, Gamma, gain, abar, delta, dt = (model.Phi, model.Gamma, model.gain, inp.abar,
                                         inp.delta, inp.dt)
    n, order = meas.shape[0], Phi.shape[0]
    zb0, zb1, zb2 = 0.0, 0.0, 0.0
    for j in range(n):
        zj = z[j]
        for i in range(order):
            s = 0.0
            for m in range(order):
                s += zj[m] * Phi[i, m]
            s += abar[j] * Gamma[i]
            if i == 0:
                zb0 = s
            elif i == 1:
                zb1 = s
            else:
                zb2 = s
        if order == 3:  # position row: ∫∫a over the period = h²/2 (ā − δ/6)
            zb0 -= (dt * dt / 12.0) * delta[j]
        err = meas[j] - zb0
        zj[0] = zb0 + err * gain[j, 0]
        zj[1] = zb1 + err * gain[j, 1]
        if order == 3:
            zj[2] = zb2 + err * gain[j, 2]
        f[j] = zj[order - 1]
    matvec(inp.M_new, f, hat)


@njit(cache=True)
def _update_batch(model, Z, x, position, HAT):  # pragma: no cover - compiled
    f = np.empty(HAT.shape[1])
    for b in range(HAT.shape[0]):
        inp = run_input(x, b)
        eso_step(model, Z[b], inp.q if position else inp.v, inp, HAT[b], f)


@njit(cache=True, _nrt=False, inline="always")
def eso_update(row, ob, st, b, inp, ws, wm):  # pragma: no cover - compiled
    """The compiled loop's update of run b (estimate row ``row``), measuring q̇."""
    eso_step(ESOModel(ob.es_Phi, ob.es_Gamma, ob.es_gain), st.es_z[b], inp.v, inp,
             st.hat[row, b], ws[_X])


@njit(cache=True, _nrt=False, inline="always")
def eso_position_update(row, ob, st, b, inp, ws, wm):  # pragma: no cover - compiled
    """The compiled loop's update of run b (estimate row ``row``), measuring q."""
    eso_step(ESOModel(ob.ep_Phi, ob.ep_Gamma, ob.ep_gain), st.ep_z[b], inp.q, inp,
             st.hat[row, b], ws[_X])


@register("eso")
class ExtendedStateObserver(CompiledObserver):
    """Model-assisted velocity-based 2nd-order linear ESO, one per joint.

    Model (model-assisted input u_0 = τ − Ŝq̇ − ĝ, b_0 = M̂⁻¹, i.e. 1/M̂_ii for a diagonal M̂)::

        q̈ = b_0 u_0 + f,    f = M̂⁻¹ τ_dist [rad/s²],    τ̂_dist = M̂ f̂ [N·m]

    Continuous observer with e = q̇ − z_1: ż_1 = z_2 + b_0 u_0 + 2ω e, ż_2 = ω² e, so
    f̂/f = ω²/(s + ω)². Discrete ZOH current estimator (Miklosovic et al. 2006): with
    β = e^{−ωh}, Φ = [[1, h], [0, 1]], Γ = [h, 0]ᵀ (acting on b_0 u_0) and
    L = [1 − β², (1 − β)²/h]ᵀ, both error poles sit at β. At t_k (torque τ_{k-1} held over
    the period, b_0 u_0 taken as the trapezoidal interval average ā_k of :mod:`.acceleration`):

        z̄ = Φ z_{k-1} + Γ ā_k,    z_k = z̄ + L (y_k − z̄_1),    y_k = q̇_k.

    Using b_0 = M̂⁻¹ (not only its diagonal) keeps τ̂ = M̂ f̂ exact for a non-diagonal M̂.
    Initialised at z_1 = q̇_0 and z_2 = 0 (no start-up peaking).

    Default ω = 149 rad/s: the −3 dB bandwidth of (ω/(s + ω))² is 0.644 ω = 96 rad/s, which
    matches the NDOB's −3 dB bandwidth of 95.8 rad/s.
    """

    _ORDER = 2
    _DEFAULT_OMEGA = 149.0

    def __init__(self, n: int, omega: float | np.ndarray | None = None):
        """Create the observer.

        Args:
            n: Number of joints.
            omega: Observer bandwidth ω [rad/s] (all poles at −ω): scalar, (n,) or diagonal
                (n, n), > 0. None gives the bandwidth-matched default of the class.

        Raises:
            GainError: If omega is invalid.
        """
        self.n = n
        omega = self._DEFAULT_OMEGA if omega is None else omega
        self.omega = positive_diagonal(omega, n, "omega")
        self._acc = ModelAcceleration()
        self._batch: int | None = None

    #: The compiled loop's form (:mod:`phantom_ctrl.sim.core.kernel_observers`).
    compiled_update = staticmethod(eso_update)

    @classmethod
    def _prefix(cls) -> str:
        return "es" if cls._ORDER == 2 else "ep"

    @classmethod
    def compiled_absent(cls, n: int) -> dict:
        """The loop's parameter names, with placeholder values of their shapes and types."""
        o, pre = cls._ORDER, cls._prefix()
        return {f"{pre}_Phi": np.zeros((o, o)), f"{pre}_Gamma": np.zeros(o),
                f"{pre}_gain": np.zeros((n, o))}

    def compiled_parameters(self, A0: np.ndarray, M0: np.ndarray, const: bool, dt: float) -> dict:
        """Φ, Γ and the current-estimator gains at dt."""
        Phi, Gamma, gain = self.discrete_model(dt)
        pre = self._prefix()
        return {f"{pre}_Phi": Phi, f"{pre}_Gamma": Gamma, f"{pre}_gain": gain}

    @classmethod
    def compiled_state(cls, q: np.ndarray, v: np.ndarray, M0: np.ndarray, params: dict) -> dict:
        """Per-run state at t = 0: z_1 = the measured state (and z_2 = q̇_0 for order 3)."""
        B, n = q.shape
        z = np.zeros((B, n, cls._ORDER))
        z[..., 0] = v if cls._ORDER == 2 else q
        if cls._ORDER == 3:
            z[..., 1] = v
        return {f"{cls._prefix()}_z": z}

    def start(self, q: np.ndarray, v: np.ndarray, terms0: DynamicsTerms) -> None:
        """z_1 = the measured state, the intermediate state at q̇_0 and f̂ = 0."""
        self._z = self.compiled_state(q, v, terms0.M, {})[f"{self._prefix()}_z"]

    def advance(self, x: Any, dt: float) -> np.ndarray:
        """τ̂_dist = M̂ f̂ of every run after one period."""
        if dt != self._dt:
            self._set_gains(dt)
        hat = np.empty((x.tau.shape[0], self.n))
        _update_batch(ESOModel(self._Phi, self._Gamma, self._gain), self._z, x,
                      self._ORDER == 3, hat)
        return hat

    def error_matrix(self, dt: float) -> np.ndarray:
        """Per-joint discrete estimation-error map (I − LC)Φ, shape (n, order, order).

        Its eigenvalues are the error poles, all at β = e^{−ωh} by construction.
        """
        self._set_gains(dt)
        eye = np.eye(self._ORDER)
        lc = np.zeros((self.n, self._ORDER, self._ORDER))
        lc[:, :, 0] = self._gain
        return (eye - lc) @ self._Phi

    def discrete_model(self, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Φ (order, order), Γ (order,) and the current-estimator gains (n, order) at dt [s]."""
        h, b = dt, np.exp(-self.omega * dt)
        if self._ORDER == 2:
            Phi = np.array([[1.0, h], [0.0, 1.0]])
            Gamma = np.array([h, 0.0])
            gains = [1.0 - b**2, (1.0 - b) ** 2 / h]
        else:
            Phi = np.array([[1.0, h, h * h / 2], [0.0, 1.0, h], [0.0, 0.0, 1.0]])
            Gamma = np.array([h * h / 2, h, 0.0])
            gains = [1.0 - b**3, 1.5 / h * (1.0 - b) ** 2 * (1.0 + b), (1.0 - b) ** 3 / h**2]
        return Phi, Gamma, np.stack(gains, axis=-1)

    @property
    def order(self) -> int:
        """Observer order: 2 (velocity measured) or 3 (position measured)."""
        return self._ORDER

    def _set_gains(self, dt: float) -> None:
        """Discrete Φ, Γ and the per-joint current-estimator gains (n, order) for dt [s]."""
        self._Phi, self._Gamma, self._gain = self.discrete_model(dt)
        self._dt = dt


@register("eso_position")
class PositionExtendedStateObserver(ExtendedStateObserver):
    """Model-assisted position-based 3rd-order linear ESO (measures q only), one per joint.

    States z_1 ≈ q, z_2 ≈ q̇, z_3 ≈ f = M̂⁻¹ τ_dist; continuous form with e = q − z_1:
    ż_1 = z_2 + 3ωe, ż_2 = z_3 + b_0 u_0 + 3ω²e, ż_3 = ω³e, so f̂/f = ω³/(s + ω)³. Discrete ZOH
    current estimator with Φ = [[1, h, h²/2], [0, 1, h], [0, 0, 1]], Γ = [h²/2, h, 0]ᵀ and
    L = [1 − β³, 3/(2h)(1 − β)²(1 + β), (1 − β)³/h²]ᵀ (triple pole at β = e^{−ωh}); the update
    order and u_0 are those of :class:`ExtendedStateObserver`, except that the position row
    uses the endpoint-weighted ⅔a_{k-1} + ⅓a_k (exact double integral of a linearly varying
    model acceleration) instead of ā. Initialised at z_1 = q_0,
    z_2 = q̇_0, z_3 = 0. Encoder quantisation is amplified ∝ ω³.

    Default ω = 188 rad/s: the −3 dB bandwidth of (ω/(s + ω))³ is 0.510 ω = 96 rad/s, which
    matches the NDOB's −3 dB bandwidth of 95.8 rad/s.
    """

    _ORDER = 3
    _DEFAULT_OMEGA = 188.0
    compiled_update = staticmethod(eso_position_update)
