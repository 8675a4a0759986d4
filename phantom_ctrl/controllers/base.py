"""The controller contract: the Python protocol and the compiled law (model + data + step).

A controller is one module (``phantom_ctrl/controllers/``; every module of the package is
imported with it, so nothing else is edited to add one). It holds:

1. its ``controller:`` config section and factory, registered in
   :data:`phantom_ctrl.components.CONTROLLERS` (``controller.type`` names it);
2. a class with ``reset(state0)`` and ``compute(state, reference, terms) -> tau`` (the
   :class:`Controller` protocol: what the NumPy engine calls);
3. for the compiled loop (and any robot): a **model**, a namedtuple of the law's frozen
   parameters, returned by the class's ``compiled_law(n)``; a **data** factory
   ``data(model, n)`` returning a namedtuple of the law's scratch, by name (one per thread);
   and one compiled **step** ``step(model, data, inp, tau)`` writing τ [N·m] of one run from a
   :data:`ControlInput`. ``@compiled_law(Model, data)`` on the step registers the three: the
   loop calls the step registered for the type of its model (:func:`control_law`), looked up
   when the loop is compiled, so a law registered at any time before its first run is compiled
   (one defined outside the package in each process: :func:`cacheable`);
4. ``uses_inverse_inertia`` (optional, default False): True when the step reads M̂⁻¹
   (``inp.A``), so that the loop inverts a configuration-dependent M̂ every period for it;
5. optionally ``linear_gains(J, M_hat) -> (K_q, D_q)``, the law linearised at rest about a
   posture (joint stiffness and damping, (n, n)), for the build-time stability check of the
   plant's step (:mod:`phantom_ctrl.sim.checks.stability`); a law without it is not checked;
6. a section whose ``stiffness`` may be null (derived from the robot) keeps the gains it
   derived as the class's ``K`` and ``D`` (the section's stiffness and damping), and a
   ``null_space`` term as ``null_space``: the log's metadata reports them (``derived``).

The class's ``compute`` may call its own step for every run of a batch through
:func:`run_law`, so the Python and the compiled paths share one definition of the law.
"""

from __future__ import annotations

import functools
import inspect
from collections import namedtuple
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NamedTuple, Protocol, runtime_checkable

import numpy as np
from numba.extending import overload

from phantom_ctrl.controllers.gains import task_gain
from phantom_ctrl.errors import DivergenceError, GainError
from phantom_ctrl.jit import njit
from phantom_ctrl.linalg import INTERNAL
from phantom_ctrl.model.terms import DynamicsTerms, State

__all__ = ["Controller", "TaskReference", "ControlInput", "compiled_law", "control_law",
           "law_data", "is_compiled", "cacheable", "uncached", "run_law", "TaskLaw"]

#: What a law is given for one run each period: the state the controller sees (q, v) [rad,
#: rad/s], the run's posture target ``home`` [rad], the estimate model's terms at that state
#: (x [m], ẋ [m/s], J (3, n) [m/rad], J̇ q̇ [m/s²], M̂ (n, n) [kg·m²], its inverse A, Ŝ q̇ and
#: ĝ [N·m], named as :class:`~phantom_ctrl.model.terms.DynamicsTerms`) and the task reference
#: x_d [m], ẋ_d [m/s], ẍ_d [m/s²].
ControlInput = namedtuple("ControlInput", "q v home x xdot J Jdot_v M A Cv g xr xdr xddr")


class _Law(NamedTuple):
    step: Any
    data: Callable[[Any, int], Any]


_LAWS: dict[type, _Law] = {}


def compiled_law(model: type, data: Callable[[Any, int], Any]) -> Callable[[Any], Any]:
    """Decorator registering a compiled ``step(model, data, inp, tau)`` for the model type.

    Args:
        model: The namedtuple class of the law's parameters (its type selects the step).
        data: ``data(model, n)``: the law's scratch for n joints, a namedtuple of arrays.
    """
    def deco(step: Any) -> Any:
        known = _LAWS.get(model)
        if known is not None and known.step is not step:
            raise ValueError(f"a compiled law is registered twice for {model.__name__}")
        _LAWS[model] = _Law(step, data)
        return step
    return deco


def cacheable(model: Any) -> bool:
    """Whether compiled code for this law may go to Numba's on-disk cache: a package law.

    Numba's cache index of a function names the types of every version it holds; a version
    for a law defined elsewhere (a notebook, a test, a user's script) would name a class that
    another process may not be able to import, and that process would then fail to read the
    index at all. Such a law is compiled in each process instead (a few seconds).
    """
    return _in_package(type(model))


def _in_package(obj: Any) -> bool:
    """Whether a class or function is defined in the package (not a notebook, test or script)."""
    return obj.__module__.startswith("phantom_ctrl.")


@functools.cache
def uncached(dispatcher: Any) -> Any:
    """The compiled function ``dispatcher`` with its options, but never on the disk cache."""
    if not hasattr(dispatcher, "py_func"):  # the JIT disabled: a Python function
        return dispatcher
    options = {k: v for k, v in dispatcher.targetoptions.items() if k != "nopython"}
    return njit(cache=False, **options)(dispatcher.py_func)


def is_compiled(model: Any) -> bool:
    """Whether a step is registered for the type of this law model."""
    return type(model) in _LAWS


def law_data(model: Any, n: int) -> Any:
    """The scratch of the law ``model`` for n joints (one per thread of the loop)."""
    return _LAWS[type(model)].data(model, n)


def control_law(law, data, inp, tau):  # pragma: no cover - compiled when a caller is
    """τ [N·m] of one run into ``tau``: the step registered for the type of ``law``.

    In compiled code the step is chosen by the model's type when the caller is compiled
    (below); with the JIT disabled, by its class here.
    """
    _LAWS[type(law)].step(law, data, inp, tau)


@overload(control_law, jit_options=dict(INTERNAL, _nrt=False))
def _control_law_impl(model, data, inp, tau):
    entry = _LAWS.get(getattr(model, "instance_class", None))
    if entry is None:
        return None
    step = entry.step
    own = getattr(step, "py_func", None)
    if own is not None and _in_package(own) \
            and _STEP_ARGS == tuple(inspect.signature(own).parameters):
        # a package law's step is compiled here, as the call itself: no level that only
        # calls it (each compiled level machine-codes the law's whole call tree again)
        return own

    def impl(model, data, inp, tau):  # pragma: no cover - compiled
        step(model, data, inp, tau)
    return impl


_STEP_ARGS = ("model", "data", "inp", "tau")  # (the contract's names; Numba's overload needs them)


@njit(cache=True, _nrt=False)
def _run_batch(law, data, inp, tau):  # pragma: no cover - compiled
    for b in range(tau.shape[0]):
        control_law(law, data, ControlInput(
            inp.q[b], inp.v[b], inp.home[b], inp.x[b], inp.xdot[b], inp.J[b], inp.Jdot_v[b],
            inp.M[b], inp.A[b], inp.Cv[b], inp.g[b], inp.xr[b], inp.xdr[b], inp.xddr[b]),
            tau[b])


def run_law(law: Any, state: State, reference: TaskReference, terms: DynamicsTerms,
            home: np.ndarray | None = None, inverse: bool = True) -> np.ndarray:
    """τ (B, n) [N·m] of a registered law for every run of a batch (its own compiled step).

    Args:
        law: The law's model (a class's ``compiled_law(n)``).
        state: The state the controller sees, (B, n).
        reference: The task reference, (B, 3) or broadcastable.
        terms: The estimate model's terms at ``state``.
        home: The posture target of every run (B, n) [rad]; None: the state's q.
        inverse: Whether the law reads M̂⁻¹ (``inp.A``); False skips the inverses (``inp.A``
            then holds M̂, unread).
    """
    B, n = terms.Cv.shape

    def c(a: Any, shape: tuple[int, ...]) -> np.ndarray:
        return _frozen(np.broadcast_to(np.asarray(a, dtype=float), shape))

    q = c(state.q, (B, n))
    M = c(terms.M, (B, n, n))
    A = _frozen(np.linalg.inv(M)) if inverse else M
    inp = ControlInput(q, c(state.v, (B, n)), q if home is None else c(home, (B, n)),
                       c(terms.x, (B, 3)), c(terms.xdot, (B, 3)), c(terms.J, (B, 3, n)),
                       c(terms.Jdot_v, (B, 3)), M, A,
                       c(terms.Cv, (B, n)), c(terms.g, (B, n)), c(reference.x, (B, 3)),
                       c(reference.xdot, (B, 3)), c(reference.xddot, (B, 3)))
    tau = np.empty((B, n))
    data = law_data(law, n)
    (_run_batch if cacheable(law) else uncached(_run_batch))(_frozen(law), data, inp, tau)
    return tau


def _frozen(value: Any) -> Any:
    """``value`` with every array (also inside namedtuples) C-contiguous and read-only.

    The inputs of :func:`_run_batch` then have one Numba type per law, whatever arrays the
    caller had (writable or not, broadcast or not): one compilation per law, not one per
    combination.
    """
    if isinstance(value, np.ndarray):
        out = np.ascontiguousarray(value)
        if out.flags.writeable:
            out = out.view()
            out.flags.writeable = False
        return out
    if isinstance(value, tuple) and hasattr(value, "_fields"):
        return type(value)(*(_frozen(v) for v in value))
    return value


@dataclass(frozen=True)
class TaskReference:
    """Task-space reference at one instant for B runs.

    Attributes:
        x: Desired position, shape (B, 3) [m].
        xdot: Desired velocity, shape (B, 3) [m/s].
        xddot: Desired acceleration, shape (B, 3) [m/s²].
    """

    x: np.ndarray
    xdot: np.ndarray
    xddot: np.ndarray


@runtime_checkable
class Controller(Protocol):
    """Feedback law ``compute(state, reference, terms) -> tau`` (B, n) [N·m].

    ``terms`` are the *estimate* model's terms at ``state`` (the controller never sees the truth).
    """

    def reset(self, state0: State) -> None:
        """Re-initialise any internal state."""
        ...

    def compute(self, state: State, reference: TaskReference, terms: DynamicsTerms) -> np.ndarray:
        """Return the commanded joint torque (B, n) [N·m]."""
        ...


class TaskLaw:
    """What the task-space laws with an optional null-space posture term share.

    Task gains K, D (scalar, (3,) diagonal or (3, 3); D None: 2·√K), the λ [m] of the law's
    singular damping (None: the law's default for the arm's shape), the posture term (a
    :class:`~phantom_ctrl.controllers.null_space.NullSpacePosture` or None); ``compute`` runs
    the subclass's compiled law for every run (:func:`run_law`), posture target included.

    Raises:
        GainError: On invalid gains or a negative λ.
    """

    #: The task stiffness when none is given (each law's own unit).
    default_stiffness: float = 1.0

    def __init__(self, stiffness: Any = None, damping: Any = None,
                 singular_damping: float | None = None, null_space: Any = None):
        if stiffness is None:
            stiffness = self.default_stiffness
        self.K = task_gain(stiffness, "stiffness")
        self.D = task_gain(2.0 * np.sqrt(self.K) if damping is None else damping, "damping")
        if singular_damping is not None and not (
            np.isfinite(singular_damping) and singular_damping >= 0
        ):
            raise GainError(f"singular_damping must be >= 0 [m], got {singular_damping}")
        self.singular_damping = None if singular_damping is None else float(singular_damping)
        self.null_space = null_space

    def law_parts(self, n: int) -> tuple[Any, Any, float, Any]:
        """(K, D, λ [m], the posture term's model or None) of the compiled law for n joints."""
        from phantom_ctrl.controllers.jacobian import singular_damping

        ns = self.null_space
        return (self.K, self.D, singular_damping(self.singular_damping, n),
                None if ns is None else ns.compiled(n))

    @property
    def uses_inverse_inertia(self) -> bool:
        """Whether the law reads M̂⁻¹: its dynamically consistent null-space term does."""
        return self.null_space is not None

    def reset(self, state0: State) -> None:
        """Reset the null-space term (the law itself is stateless)."""
        if self.null_space is not None:
            self.null_space.reset(state0)

    def compute(self, state: State, reference: TaskReference, terms: DynamicsTerms) -> np.ndarray:
        """Commanded torque (B, n) [N·m] for the task reference and estimate-model terms.

        Raises:
            DivergenceError: If the torque is not finite (a singular J with λ = 0, NaN input).
        """
        ns = self.null_space
        law = self.compiled_law(terms.Cv.shape[1])  # type: ignore[attr-defined]
        tau = run_law(law, state, reference, terms, None if ns is None else ns.home(state),
                      self.uses_inverse_inertia)
        if not np.isfinite(tau).all():
            raise DivergenceError.non_finite_torque(float(state.t))
        return tau
