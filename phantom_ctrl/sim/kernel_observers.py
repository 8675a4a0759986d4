"""The observers inside the compiled loop: each one's own compiled update, for any n.

Every observer module of :mod:`phantom_ctrl.observers` holds its per-run step (``ndob_step``,
``gmo_step``, …), which its class calls for each run of a batch, and its ``compiled_update``,
which calls the same step on the loop's bundles: the equations exist once. :func:`observe`
forms the interval averages Ā, ā, δ of :func:`~phantom_ctrl.observers.acceleration
.interval_averages` once per period for all of them, for a constant or configuration-dependent
M̂, and calls the update of every class of :func:`~phantom_ctrl.observers.base
.compiled_classes` in turn; each reads its parameters (``ob``) and state (``st``) from the
namedtuples of :mod:`phantom_ctrl.sim.lowering` and does nothing when its observer is absent.
The sequence of calls is assembled from the registry when the loop is compiled, so adding an
observer is one module.

Scratch rows: the updates share ``ws`` / ``wm`` as scratch and read the averages from
``ws[8]`` (ā), ``ws[9]`` (δ) and ``wm[8]`` (Ā), which none of them writes; so their order
does not matter.
"""

from __future__ import annotations

from typing import Any

from numba import njit
from numba.extending import overload

from phantom_ctrl.linalg import INTERNAL
from phantom_ctrl.observers.acceleration import interval_averages
from phantom_ctrl.observers.base import compiled_classes

__all__ = ["observe", "every_update"]


def every_update(ob, st, b, q, v, tau, n_prev, n_new, Abar, abar, delta, A_new, M_new, const,
                 dt, ws, wm):  # pragma: no cover - compiled
    """Call each compiled observer class's update in turn (see the module).

    In compiled code the sequence is assembled when the caller is compiled; this body runs
    it when the JIT is disabled.
    """
    _sequence(_updates())(ob, st, b, q, v, tau, n_prev, n_new, Abar, abar, delta, A_new, M_new,
                          const, dt, ws, wm)


def _updates() -> tuple[Any, ...]:
    return tuple(cls.compiled_update for cls in compiled_classes())


def _sequence(updates: tuple[Any, ...], j: int = 0) -> Any:
    """A function calling ``updates[j:]`` in turn, update j with its slot index j."""
    if j == len(updates):
        def done(ob, st, b, q, v, tau, n_prev, n_new, Abar, abar, delta, A_new, M_new, const,
                 dt, ws, wm):  # pragma: no cover - compiled
            return None
        return done
    first, rest = updates[j], njit(inline="always")(_sequence(updates, j + 1))

    def link(ob, st, b, q, v, tau, n_prev, n_new, Abar, abar, delta, A_new, M_new, const, dt,
             ws, wm):  # pragma: no cover - compiled
        first(j, ob, st, b, q, v, tau, n_prev, n_new, Abar, abar, delta, A_new, M_new, const,
              dt, ws, wm)
        rest(ob, st, b, q, v, tau, n_prev, n_new, Abar, abar, delta, A_new, M_new, const, dt,
             ws, wm)
    return link


@overload(every_update, inline="always")
def _every_update(ob, st, b, q, v, tau, n_prev, n_new, Abar, abar, delta, A_new, M_new, const,
                  dt, ws, wm):
    return _sequence(_updates())


@njit(cache=True, _nrt=False, **INTERNAL)
def observe(ob, st, b, q, v, n_new, A_new, M_new, const, dt, ws, wm):  # pragma: no cover
    """Update every enabled observer of run b with the torque of the last period.

    ``A_new`` = M̂_k⁻¹ and ``M_new`` = M̂_k at the new sample; ``const``: M̂ does not change.
    """
    n = q.shape[0]
    tau, n_prev, A_prev = st.tau[b], st.n[b], st.A[b]
    abar, delta, w, a_prev = ws[8], ws[9], ws[10], ws[11]
    Abar = wm[8][:n, :n]
    interval_averages(const, A_prev, A_new, tau, n_prev, n_new, Abar, abar, delta, w, a_prev)
    every_update(ob, st, b, q, v, tau, n_prev, n_new, Abar, abar, delta, A_new, M_new, const,
                 dt, ws, wm)
    for i in range(n):
        n_prev[i] = n_new[i]
        for j in range(n):
            A_prev[i, j] = A_new[i, j]
