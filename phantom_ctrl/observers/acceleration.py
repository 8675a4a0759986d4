"""Interval averages of the estimate model's inverse inertia and acceleration.

The observers that work in velocity or acceleration coordinates (NDOB, ESO, DKF) need, for one
zero-order-hold period [t_{k-1}, t_k] with the applied torque τ_{k-1}, the trapezoidal averages

    Ā_k = ½ (M̂_{k-1}⁻¹ + M̂_k⁻¹)                                   [1/(kg·m²)]
    ā_k = ½ [M̂_{k-1}⁻¹ (τ_{k-1} − n_{k-1}) + M̂_k⁻¹ (τ_{k-1} − n_k)],  n = Ŝ q̇ + ĝ  [rad/s²]

so that the measured velocity increment is q̇_k − q̇_{k-1} = h (ā_k + Ā_k τ_dist) + O(h³).
The position increment needs the endpoint-weighted ⅔a_{k-1} + ⅓a_k = ā_k − δ_k/6, with
δ_k = a_k − a_{k-1} the change of the model acceleration over the period.
Averaging the state-dependent terms (docs/algorithms.md, "interval averages") keeps the
discrete observers unbiased along a moving trajectory; evaluating them at one end of the period
would leave an O(h) bias.

:func:`interval_averages` is the per-run step, compiled; the 1 kHz loop calls it once per
period for all its observers, and :class:`ModelAcceleration` calls it for each run of a batch.
The momentum observers (GMO, SMO) share :func:`momentum_residual` instead.
"""

from __future__ import annotations

from collections import namedtuple
from typing import Any

import numpy as np

from phantom_ctrl.jit import njit
from phantom_ctrl.linalg import INTERNAL, inverse, matvec
from phantom_ctrl.model.terms import DynamicsTerms, State

__all__ = ["ModelAcceleration", "interval_averages", "momentum_residual", "ObserverBatch",
           "run_input", "ROW_ABAR", "ROW_DELTA",
           "ROW_AVG_W", "ROW_AVG_A", "MAT_ABAR", "ObserverInput"]

# The compiled loop's observer scratch: a (12, n) block of vectors and a (10, 2n, 2n + 1)
# block of matrices, shared by the observers of a run. The loop forms the interval averages
# ā, δ, Ā once per period in these rows (their temporaries in the next two); every update
# reads the averages and keeps its own scratch in the other rows (vectors 0–7, matrices 0–7
# and 9), declared by name in its module.
ROW_ABAR, ROW_DELTA, ROW_AVG_W, ROW_AVG_A = 8, 9, 10, 11
MAT_ABAR = 8

#: What every observer's compiled update is given for one run each period: the state q, v
#: [rad, rad/s], the torque τ held over the period [N·m], n = Ŝq̇ + ĝ at the previous and the
#: new sample [N·m], the interval averages Ā (n, n), ā [1/s²·…], δ, M̂⁻¹ and M̂ at the new
#: sample, whether M̂ is constant, and the period dt [s].
ObserverInput = namedtuple("ObserverInput",
                           "q v tau n_prev n_new Abar abar delta A_new M_new const dt")

#: The same for every run of a batch, each array with a leading run axis (``const`` and ``dt``
#: shared): what an observer class's ``update`` hands its compiled step, from
#: :meth:`ModelAcceleration.inputs`; :func:`run_input` takes run b's :data:`ObserverInput`.
ObserverBatch = namedtuple("ObserverBatch",
                           "q v tau n_prev n_new Abar abar delta A_new M_new const dt")
assert ObserverBatch._fields == ObserverInput._fields  # (run_input copies them in order)


@njit(cache=True, _nrt=False, inline="always")
def run_input(x, b):  # pragma: no cover - compiled
    """Run b's :data:`ObserverInput` of an :data:`ObserverBatch`."""
    return ObserverInput(x.q[b], x.v[b], x.tau[b], x.n_prev[b], x.n_new[b], x.Abar[b],
                         x.abar[b], x.delta[b], x.A_new[b], x.M_new[b], x.const, x.dt)


@njit(cache=True, _nrt=False, **INTERNAL)
def interval_averages(inp, A_prev, w, a_prev):  # pragma: no cover - compiled
    """Ā, ā and δ of one run into ``inp.Abar``, ``inp.abar``, ``inp.delta``.

    From the :data:`ObserverInput` ``inp`` (τ, n_prev, n_new, M̂⁻¹ at the new sample) and
    M̂⁻¹ at the previous one, ``A_prev``; w, a_prev: (n,) scratch. ``inp.const``: M̂ did not
    change (A_prev = A_new), so ā = A (τ − ½(n_prev + n_new)) and δ = A (n_prev − n_new).
    """
    tau, n_prev, n_new, A_new = inp.tau, inp.n_prev, inp.n_new, inp.A_new
    Abar, abar, delta = inp.Abar, inp.abar, inp.delta
    n = tau.shape[0]
    if inp.const:
        for i in range(n):
            w[i] = tau[i] - 0.5 * (n_prev[i] + n_new[i])
        matvec(A_new, w, abar)
        for i in range(n):
            w[i] = n_prev[i] - n_new[i]
        matvec(A_new, w, delta)
        for i in range(n):
            for j in range(n):
                Abar[i, j] = A_new[i, j]
        return
    for i in range(n):
        w[i] = tau[i] - n_prev[i]
    matvec(A_prev, w, a_prev)
    for i in range(n):
        w[i] = tau[i] - n_new[i]
    matvec(A_new, w, delta)
    for i in range(n):
        abar[i] = 0.5 * (a_prev[i] + delta[i])
        delta[i] = delta[i] - a_prev[i]
        for j in range(n):
            Abar[i, j] = 0.5 * (A_prev[i, j] + A_new[i, j])


@njit(cache=True, _nrt=False, **INTERNAL)
def momentum_residual(inp, M_prev, v_prev, x):  # pragma: no cover - compiled
    """The momentum observers' interval average of τ_dist [N·m] of one run into ``x``.

    From the :data:`ObserverInput` ``inp`` (M̂, q̇, τ, n of both samples, dt) and M̂, q̇ of the
    previous sample (``M_prev``, ``v_prev``).

    x = ½(M̂_k + M̂_{k-1})(q̇_k − q̇_{k-1})/h − τ_{k-1} + ½(n_k + n_{k-1}) (the general,
    non-Christoffel form: dM̂/dt q̇ as the finite difference of M̂ times the mean velocity);
    ``M_prev`` and ``v_prev`` then become the new sample's.
    """
    M_new, v, tau, n_prev, n_new, dt = inp.M_new, inp.v, inp.tau, inp.n_prev, inp.n_new, inp.dt
    n = v.shape[0]
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += 0.5 * (M_new[i, j] + M_prev[i, j]) * (v[j] - v_prev[j])
        x[i] = s / dt - tau[i] + 0.5 * (n_new[i] + n_prev[i])
    for i in range(n):
        v_prev[i] = v[i]
        for j in range(n):
            M_prev[i, j] = M_new[i, j]


@njit(cache=True)
def _step_batch(x, A_prev):  # pragma: no cover - compiled
    """:func:`interval_averages` of every run of the batch ``x`` (A_new = M_new⁻¹ unless const)."""
    n = x.tau.shape[1]
    w, a_prev, lu = np.empty(n), np.empty(n), np.empty((n, 2 * n + 1))
    for b in range(x.tau.shape[0]):
        if not x.const:
            inverse(x.M_new[b], x.A_new[b], lu)
        interval_averages(run_input(x, b), A_prev[b], w, a_prev)


def _read_only(a: Any) -> np.ndarray:
    """``a`` as a read-only C-contiguous float64 array (a view when it is one already).

    The batch's inputs have one array type whoever passes them (the engine's state is
    read-only, a caller's array may not be): for Numba a writable and a read-only array are
    two types, each a compilation of every observer's batch step.
    """
    x = np.ascontiguousarray(a, dtype=float)
    if x.flags.writeable:
        x = x.view()
        x.flags.writeable = False
    return x


class ModelAcceleration:
    """Track M̂⁻¹ and n = Ŝq̇ + ĝ of every run between updates and form the interval averages.

    M̂⁻¹ is recomputed only when M̂ changes (the paper's M̂ = 1e-3·I is inverted once).

    Attributes:
        M: Inertia at the latest sample, (B, n, n) [kg·m²].
        A: Its inverse at the latest sample [1/(kg·m²)].
        changed: Whether M̂ changed at the latest :meth:`inputs`.
    """

    def __init__(self, M_const: np.ndarray | None = None):
        """Create the tracker.

        Args:
            M_const: A constant inertia (n, n) [kg·m²] to use instead of ``terms.M``.
        """
        self._const = M_const
        self.M: np.ndarray = np.empty((0, 0, 0))
        self.A: np.ndarray = np.empty((0, 0, 0))
        self.changed = False
        self._n_prev = np.empty((0, 0))

    def reset(self, terms0: DynamicsTerms) -> None:
        """Start from the terms at t = 0."""
        B = terms0.Cv.shape[0]
        M = terms0.M if self._const is None else self._const
        self.M = np.array(np.broadcast_to(M, (B,) + np.shape(M)[-2:]), dtype=float, order="C")
        self.A = np.ascontiguousarray(np.linalg.inv(self.M))
        self.changed = True
        self._n_prev = np.array(terms0.Cv + terms0.g, dtype=float)

    def inputs(self, state: State, tau: np.ndarray, terms: DynamicsTerms, dt: float) -> Any:
        """Advance to the new sample: every run's :data:`ObserverInput`, as an ObserverBatch.

        Args:
            state: The state at the new sample, (B, n) [rad, rad/s].
            tau: Torque applied over the period, (B, n) [N·m].
            terms: Estimate-model terms at the new sample.
            dt: The period [s].
        """
        n_new = np.ascontiguousarray(terms.Cv + terms.g, dtype=float)
        n_prev, self._n_prev = self._n_prev, n_new
        self.changed = self._const is None and not np.array_equal(terms.M, self.M)
        A_prev = self.A
        if self.changed:
            self.M = np.array(np.broadcast_to(terms.M, self.M.shape), dtype=float, order="C")
            self.A = np.empty_like(self.M)
        tau = _read_only(tau)
        B, n = tau.shape
        q, v = _read_only(state.q), _read_only(state.v)
        x = ObserverBatch(q, v, tau, n_prev, n_new, np.empty((B, n, n)), np.empty((B, n)),
                          np.empty((B, n)), self.A, self.M, not self.changed, float(dt))
        _step_batch(x, A_prev)
        return x
