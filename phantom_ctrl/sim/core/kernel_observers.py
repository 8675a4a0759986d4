"""The observers inside the compiled loop: each one's own compiled update, for any n.

Every observer module of :mod:`phantom_ctrl.observers` holds its per-run step (``ndob_step``,
``gmo_step``, …), which its class calls for each run of a batch, and its ``compiled_update``,
which calls the same step on the loop's bundles: the equations exist once. :func:`observe`
forms the interval averages Ā, ā, δ of :func:`~phantom_ctrl.observers.acceleration
.interval_averages` once per period for all of them, for a constant or configuration-dependent
M̂, and calls the update of every observer the run has; each reads its parameters (``ob``) and
state (``st``) from the namedtuples of :mod:`phantom_ctrl.sim.core.lowering`.

Which observers a run has is part of the loop's type: ``ob.slot`` holds, per class of its
:class:`ObserverLayout` (the classes registered when the package was imported, then any
registered later that the run has), the row of its estimate, or None when the run has no
such observer. :func:`every_update` calls the updates of the classes present, so a loop
compiled for one set of observers contains only their code (compiling all six updates into
every loop lengthened the first run: docs/design.md §6); another set is another
compilation, cached like the first. The sequence of calls is assembled from the registry,
so adding an observer is one module.

Scratch rows: the updates share ``ws`` / ``wm`` as scratch and read the averages from the
rows :mod:`phantom_ctrl.observers.acceleration` names (``ROW_ABAR``: ā, ``ROW_DELTA``: δ,
``MAT_ABAR``: Ā), which none of them writes; so their order does not matter.
"""

from __future__ import annotations

from collections import namedtuple
from functools import cache
from typing import Any, NamedTuple

import numpy as np
from numba import types
from numba.extending import overload

from phantom_ctrl.jit import define, njit
from phantom_ctrl.linalg import INTERNAL, block
from phantom_ctrl.observers.acceleration import (
    MAT_ABAR,
    ROW_ABAR,
    ROW_AVG_A,
    ROW_AVG_W,
    ROW_DELTA,
    ObserverInput,
    interval_averages,
)

__all__ = ["observe", "every_update", "ObserverLayout", "ObserverSample", "observer_layout",
           "layout_of"]


_namedtuple: Any = namedtuple  # the fields come from the observer classes, not literals
_STATE0 = (np.zeros((1, 1)), np.zeros((1, 1)), np.ones((1, 1, 1)))
_RUN_FIELDS = ("q", "v", "tau", "n", "A", "hat", "home", "sn_q", "sn_v", "sn_buf", "nn_v", "nn_a")


class ObserverLayout(NamedTuple):
    """The loop's observer bundles for one tuple of compiled observer classes.

    ``classes`` in the order of ``ObserverSet.slot``; ``state_keys`` each class's state fields.
    """

    classes: tuple[Any, ...]
    ObserverSet: Any
    RunState: Any
    state_keys: dict[Any, tuple[str, ...]]


_LAYOUTS: dict[Any, ObserverLayout] = {}  # by ObserverSet type (a class per layout)


@cache
def observer_layout(classes: tuple[Any, ...], module: str | None = None) -> ObserverLayout:
    """The ObserverSet and RunState types for these compiled observer classes (one per tuple).

    ``module``: the module that will hold the two types by those names (so that they pickle,
    e.g. into Numba's cache index); None for a layout no module holds.
    """
    keys = {cls: tuple(cls.compiled_state(*_STATE0, cls.compiled_absent(1))) for cls in classes}
    obs = _namedtuple("ObserverSet", ("slot", "comp") + tuple(
        key for cls in classes for key in cls.compiled_absent(1)), module=module)
    run = _namedtuple("RunState", _RUN_FIELDS + tuple(
        key for cls in classes for key in keys[cls]), module=module)
    layout = ObserverLayout(classes, obs, run, keys)
    _LAYOUTS[obs] = layout
    return layout


def layout_of(ob: Any) -> ObserverLayout:
    """The layout an ObserverSet (or its type) was built with."""
    return _LAYOUTS[ob if isinstance(ob, type) else type(ob)]


_ARGS = "ob, st, b, inp, ws, wm"


@cache
def _sequence(classes: tuple[Any, ...], present: tuple[int, ...]) -> Any:
    """A function of :data:`_ARGS` that calls the update of each class j in ``present``.

    Its source is one call per update, ``update_j(ob.slot[j], *args)``, written here from the
    registry: one flat function (the updates are inlined into it), compiled once per set of
    observers and called by :func:`observe`. Not inlined into :func:`observe`: Numba compiles
    an inlined overload in full to type it and then compiles its code again in the caller.
    Written once per set of observers (with the JIT disabled it is called every period).
    """
    namespace: dict[str, Any] = {f"update_{j}": classes[j].compiled_update for j in present}
    calls = "".join(f"    update_{j}(ob.slot[{j}], {_ARGS})\n" for j in present)
    return define("sequence", _ARGS, calls + "    return None\n", namespace)


def every_update(ob, st, b, inp, ws, wm):  # pragma: no cover - compiled when a caller is
    """Update each observer of ``ob.slot`` that is present (its row not None).

    In compiled code the set is read from the type of ``ob.slot`` (below); with the JIT
    disabled it is read from its values.
    """
    present = tuple(j for j, row in enumerate(ob.slot) if row is not None)
    _sequence(layout_of(ob).classes, present)(ob, st, b, inp, ws, wm)


@overload(every_update, jit_options=dict(INTERNAL, _nrt=False))
def _every_update_impl(ob, st, b, inp, ws, wm):
    slot = ob.types[ob.fields.index("slot")]
    return _sequence(layout_of(ob.instance_class).classes,
                     tuple(j for j, t in enumerate(slot) if not isinstance(t, types.NoneType)))


#: What the loop (and the estimator) hand :func:`observe` for one run at a new sample: the
#: state it sees q, v [rad, rad/s], n = Ŝq̇ + ĝ [N·m], M̂⁻¹ and M̂ there, whether M̂ is constant,
#: and the period dt [s].
ObserverSample = namedtuple("ObserverSample", "q v n_new A_new M_new const dt")


@njit(cache=True, _nrt=False, inline="always")
def observe(ob, st, b, sample, ws, wm):  # pragma: no cover
    """Update every enabled observer of run b with the torque of the last period.

    ``sample`` an :data:`ObserverSample`; the previous sample's n and M̂⁻¹, and the torque, are
    the run's state (``st``).
    """
    q, A_new = sample.q, sample.A_new
    n = q.shape[0]
    n_prev, A_prev = st.n[b], st.A[b]
    inp = ObserverInput(q, sample.v, st.tau[b], n_prev, sample.n_new, block(wm[MAT_ABAR], n, n),
                        ws[ROW_ABAR], ws[ROW_DELTA], A_new, sample.M_new, sample.const,
                        sample.dt)
    interval_averages(inp, A_prev, ws[ROW_AVG_W], ws[ROW_AVG_A])
    every_update(ob, st, b, inp, ws, wm)
    for i in range(n):
        n_prev[i] = sample.n_new[i]
        for j in range(n):
            A_prev[i, j] = A_new[i, j]
