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

from phantom_ctrl.linalg import INTERNAL
from phantom_ctrl.observers.acceleration import interval_averages
from phantom_ctrl.observers.base import compiled_classes

__all__ = ["observe", "every_update"]


_ARGS = "ob, st, b, q, v, tau, n_prev, n_new, Abar, abar, delta, A_new, M_new, const, dt, ws, wm"


def _sequence(updates: tuple[Any, ...]) -> Any:
    """A function of :data:`_ARGS` that calls ``updates[j](j, *args)`` for each j in turn.

    Its source is one call per update, written here from the registry: one flat function,
    inlined with the updates it calls into :func:`observe`, so the sequence costs no
    compilation of its own (each compiled level above a step compiles the step again).
    """
    names = [f"update_{j}" for j in range(len(updates))]
    calls = "".join(f"    {name}({j}, {_ARGS})\n" for j, name in enumerate(names))
    namespace: dict[str, Any] = dict(zip(names, updates, strict=True))
    exec(f"def sequence({_ARGS}):\n{calls}    return None\n", namespace)  # noqa: S102
    return namespace["sequence"]


def _updates() -> tuple[Any, ...]:
    return tuple(cls.compiled_update for cls in compiled_classes())


#: The sequence of every compiled observer class's update, assembled from the registry when
#: this module is imported; inlined into :func:`observe` (the JIT off: called as Python).
every_update = njit(inline="always")(_sequence(_updates()))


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
