"""Nonlinear disturbance observer (NDOB), Eq. (7) of the paper (after Chen et al. 2000)."""

from __future__ import annotations

from collections import namedtuple
from typing import Any

import numpy as np

from phantom_ctrl.errors import ConfigError, GainError
from phantom_ctrl.jit import flag, njit
from phantom_ctrl.linalg import INTERNAL, block, matmul, matvec, solve
from phantom_ctrl.model.terms import DynamicsTerms

from .acceleration import (
    ROW_AVG_A,
    ROW_AVG_W,
    ModelAcceleration,
    ObserverInput,
    interval_averages,
    run_input,
)
from .base import CompiledObserver, register
from .gains import positive_definite

__all__ = ["NonlinearDisturbanceObserver", "NDOBModel", "NDOBState", "check_explicit_stable",
           "ndob_model", "ndob_step", "ndob_update"]

# ndob_step's scratch rows (vectors: w, Y ā, Y q̇, L w; matrices: L̄, I + hL̄, its LU) and the
# update's own interval averages with the observer's own constant M̂ (rows free in the loop's
# observer scratch: phantom_ctrl.observers.acceleration)
_W, _F, _P, _LA = 0, 1, 2, 3
_L, _IL, _LU = 0, 1, 2
_OWN_DELTA, _OWN_ABAR, _OWN_M_ABAR = 6, 7, 9


#: The NDOB's frozen parameters (:func:`ndob_model`): Y, L = Y M̂⁻¹ and W = (I + hL)⁻¹ for a
#: constant M̂, and the two switches (True or None, see :func:`ndob_step`).
NDOBModel = namedtuple("NDOBModel", "Y L W varying implicit")
#: One run's state: z and p = Y q̇ of the previous sample.
NDOBState = namedtuple("NDOBState", "z p")


def ndob_model(Y: np.ndarray, A: np.ndarray, dt: float, implicit: bool,
               varying: bool) -> NDOBModel:
    """The NDOB's parameters at the period dt [s], derived once: L = Y A, W = (I + dt L)⁻¹.

    ``A``: M̂⁻¹ (n, n) [1/(kg·m²)], constant, or the initial one when M̂ varies (then L and W
    are formed every period from Ā instead).
    """
    L = np.ascontiguousarray(Y @ A)
    W = np.linalg.inv(np.eye(Y.shape[0]) + dt * L)
    return NDOBModel(np.ascontiguousarray(Y, dtype=float), L, W, flag(varying), flag(implicit))


@njit(cache=True, _nrt=False, inline="always")
def ndob_update(row, ob, st, b, inp, ws, wm):  # pragma: no cover - compiled
    """The compiled loop's update of run b (estimate row ``row``).

    With its own constant M̂ the NDOB forms its own interval averages.
    """
    n = inp.q.shape[0]
    if ob.nd_own:  # the observer's own constant M̂
        inp = ObserverInput(inp.q, inp.v, inp.tau, inp.n_prev, inp.n_new,
                            block(wm[_OWN_M_ABAR], n, n), ws[_OWN_ABAR], ws[_OWN_DELTA], ob.nd_A,
                            ob.nd_A, ob.nd_own, inp.dt)
        interval_averages(inp, ob.nd_A, ws[ROW_AVG_W], ws[ROW_AVG_A])
    ndob_step(NDOBModel(ob.nd_Y, ob.nd_L, ob.nd_W, ob.nd_varying, ob.nd_implicit),
              ob.nd_varying, ob.nd_implicit, NDOBState(st.nd_z[b], st.nd_p[b]), inp,
              st.hat[row, b], ws, wm)


@register("ndob")
class NonlinearDisturbanceObserver(CompiledObserver):
    """The paper's NDOB, Eq. (7), discretised causally at the control period h.

    Continuous form (Eq. (7))::

        L = Y M̂⁻¹,   p = Y q̇,   ż = −L z + L (Ŝ q̇ + ĝ − τ − p),   τ̂_dist = z + p

    which gives d τ̂_dist / dt = L (τ_dist − τ̂_dist): a first-order low-pass of τ_dist with pole
    L per joint. Defaults (Table I): Y = 9.58e-2·I [N·m·s/rad] with M̂ = 1e-3·I [kg·m²] from the
    estimate model give L = 95.8 s⁻¹, i.e. a −3 dB bandwidth of 95.8 rad/s (time constant
    10.4 ms); the other observers' defaults are matched to this bandwidth.

    Discrete update at t_k (called with state_k, the torque τ_{k-1} that acted over
    [t_{k-1}, t_k) and the estimate terms at state_k). With L̄(Ŝq̇ + ĝ − τ) taken as the
    trapezoidal interval average −Y ā_k (see :mod:`.acceleration`; = L(n̄ − τ_{k-1}) for a
    constant M̂) and L̄ = Y Ā_k:

    * ``explicit``: z_k = z_{k-1} + h [−L̄ z_{k-1} + L̄(n̄ − τ_{k-1} − p_{k-1})], i.e. the rate is
      evaluated at t_{k-1} (p_{k-1} goes with z_{k-1}). Discrete pole 1 − hL; stable for hL < 2
      (checked at the first update, GainError).
    * ``implicit``: (I + hL̄) z_k = z_{k-1} + hL̄(n̄ − τ_{k-1} − p_k), the rate at t_k (p_k goes
      with z_k). Discrete pole 1/(1 + hL); stable for any gain.

    Output τ̂_k = z_k + p_k with p_k = Y q̇_k. z_0 = −Y q̇_0, so τ̂_0 = 0. For a constant τ_dist the
    estimate is exactly the discrete first-order step 1 − (1 − hL)^k (explicit) or
    1 − (1 + hL)^{−k} (implicit), up to the O(h³) error of the trapezoidal averages.
    """

    def __init__(
        self,
        n: int,
        Y: float | np.ndarray = 0.0958,
        M_hat: float | np.ndarray | None = None,
        method: str = "explicit",
    ):
        """Create the observer.

        Args:
            n: Number of joints.
            Y: Design matrix Y of Eq. (7): a scalar (times I), an (n,) diagonal or an (n, n)
                matrix whose symmetric part is positive definite [N·m·s/rad].
            M_hat: Constant M̂ of Eq. (7) (scalar, (n,) or symmetric positive-definite (n, n))
                [kg·m²]; None uses the estimate model's ``terms.M`` at every update.
            method: ``"explicit"`` or ``"implicit"`` Euler.

        Raises:
            GainError: If Y or M_hat is invalid.
            ConfigError: If ``method`` is unknown.
        """
        if method not in ("explicit", "implicit"):
            raise ConfigError(f"method must be 'explicit' or 'implicit', got {method!r}")
        self.n = n
        self.method = method
        self.Y = positive_definite(Y, n, "Y")
        self.M_hat = None if M_hat is None else positive_definite(M_hat, n, "M_hat", True)
        self._acc = ModelAcceleration(self.M_hat)
        self._batch: int | None = None

    #: The compiled loop's form (:mod:`phantom_ctrl.sim.core.kernel_observers`): its update, its
    #: parameters and its per-run state as arrays.
    compiled_update = staticmethod(ndob_update)

    @staticmethod
    def compiled_absent(n: int) -> dict:
        """The loop's parameter names, with placeholder values of their shapes and types."""
        Z = np.zeros((n, n))
        return dict(nd_implicit=None, nd_own=False, nd_varying=None, nd_Y=Z, nd_A=Z, nd_L=Z,
                    nd_W=Z)

    def compiled_parameters(self, A0: np.ndarray, M0: np.ndarray, const: bool, dt: float) -> dict:
        """Parameters for the loop: Y, and L, W precomputed for a constant M̂.

        Raises:
            GainError: If explicit Euler is unstable at dt (at the initial M̂ when it varies).
        """
        own = self.M_hat is not None
        fixed = own or const
        A = np.linalg.inv(self.M_hat) if self.M_hat is not None else A0[0]
        m = ndob_model(self.Y, A, dt, self.method == "implicit", not fixed)
        if self.method == "explicit":  # a build-time error, before any period runs
            check_explicit_stable(m.L if fixed else self.Y @ A0, dt)
        return dict(nd_implicit=m.implicit, nd_own=own, nd_varying=m.varying, nd_Y=m.Y,
                    nd_A=A, nd_L=m.L, nd_W=m.W)

    @staticmethod
    def compiled_state(q: np.ndarray, v: np.ndarray, M0: np.ndarray, params: dict) -> dict:
        """Per-run state at t = 0: z_0 = −Y q̇_0, p_0 = Y q̇_0 (so τ̂_0 = 0)."""
        p = v @ params["nd_Y"].T
        return dict(nd_z=-p, nd_p=p)

    def start(self, q: np.ndarray, v: np.ndarray, terms0: DynamicsTerms) -> None:
        """z_0 = −Y q̇_0, so the estimate starts at zero."""
        s = self.compiled_state(q, v, terms0.M, dict(nd_Y=self.Y))
        self._state = NDOBState(s["nd_z"], s["nd_p"])
        self._model: NDOBModel | None = None
        self._key: tuple | None = None

    def advance(self, x: Any, dt: float) -> np.ndarray:
        """One period of every run (L and W once while M̂⁻¹ is one constant matrix)."""
        A = x.A_new
        varying = self._acc.changed or (A.shape[0] > 1 and not np.all(A == A[0]))
        key = (dt, varying, None if varying else self._acc.A)
        last = self._key
        if self._model is None or last is None or key[:2] != last[:2] or key[2] is not last[2]:
            if self.method == "explicit" and (last is None or dt != last[0]):
                check_explicit_stable(self.Y @ x.Abar, dt)
            self._model = ndob_model(self.Y, x.Abar[0], dt, self.method == "implicit", varying)
            self._key = key
        hat = np.empty_like(self._state.z)
        _update_batch(self._model, self._state, x, hat)
        return hat


@njit(cache=True, _nrt=False, **INTERNAL)
def ndob_step(model, varying, implicit, run, inp, hat, ws, wm):  # pragma: no cover - compiled
    """One NDOB period of one run: z_k from z_{k-1}, τ̂ = z + Y q̇ into ``hat`` (the class).

    ``model`` an :data:`NDOBModel`; ``varying`` = ``model.varying`` None: L = Y Ā and
    W = (I + hL)⁻¹ are the constant ``model.L``, ``model.W``; True: L̄ = Y Ā is formed here
    (configuration-dependent M̂). ``implicit`` = ``model.implicit``: True for implicit Euler,
    None for explicit. Both are True or None and passed as arguments, so that Numba drops the
    code of the other case (it drops the code under ``x is not None`` only for an argument x
    that is None, not for a field). ``run`` an :data:`NDOBState` (z, p = Y q̇_{k-1}),
    updated in place; ``inp`` the period's
    :data:`~phantom_ctrl.observers.acceleration.ObserverInput` (v, Ā, ā, dt read);
    ws: (4, n) and wm: (3, n, n + 1) scratch.
    """
    v, dt, z, p_prev = inp.v, inp.dt, run.z, run.p
    n = v.shape[0]
    w, f, p, La = ws[_W], ws[_F], ws[_P], ws[_LA]
    L = model.L
    if varying is not None:
        L = block(wm[_L], n, n)
        matmul(model.Y, inp.Abar, L, False)
    matvec(model.Y, inp.abar, f)
    matvec(model.Y, v, p)
    for i in range(n):
        w[i] = p[i] if implicit is not None else z[i] + p_prev[i]
    matvec(L, w, La)
    for i in range(n):
        w[i] = z[i] - dt * f[i] - dt * La[i]
    if implicit is None:
        for i in range(n):
            z[i] = w[i]
    elif varying is None:
        matvec(model.W, w, z)
    else:  # (I + h L̄) z = w
        IL = block(wm[_IL], n, n)
        for i in range(n):
            for j in range(n):
                IL[i, j] = (1.0 if i == j else 0.0) + dt * L[i, j]
        solve(IL, w, z, wm[_LU])
    for i in range(n):
        p_prev[i] = p[i]
        hat[i] = z[i] + p[i]


@njit(cache=True)
def _update_batch(model, state, x, HAT):  # pragma: no cover - compiled
    n = HAT.shape[1]
    ws, wm = np.empty((4, n)), np.empty((3, n, n + 1))
    for b in range(HAT.shape[0]):
        ndob_step(model, model.varying, model.implicit, NDOBState(state.z[b], state.p[b]),
                  run_input(x, b), HAT[b], ws, wm)


def check_explicit_stable(L: np.ndarray, dt: float) -> None:
    """Raise GainError unless explicit Euler with the gain L (…, n, n) [1/s] is stable at dt."""
    eig = np.linalg.eigvals(dt * L)
    if np.any(np.abs(1.0 - eig) >= 1.0):
        raise GainError(
            f"Y: explicit Euler is unstable, max |L|·dt = {np.max(np.abs(eig)):.3g} "
            "(needs < 2); lower Y or use method='implicit'"
        )
