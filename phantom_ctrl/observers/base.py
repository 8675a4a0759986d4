"""The Observer protocol and the registry of observers by name.

An observer estimates the lumped disturbance τ_dist of docs/design.md §2,
M̂ q̈ + Ŝ q̇ + ĝ = τ + τ_dist, from the measured state, the torque that acted over the last
control period (zero-order hold) and the *estimate* model's dynamics terms.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol, runtime_checkable

import numpy as np
from pydantic import Field

from phantom_ctrl.components import Strict, compiled_owner
from phantom_ctrl.errors import ConfigError
from phantom_ctrl.model.terms import DynamicsTerms, State

__all__ = ["ObserverCfg", "Observer", "CompiledObserver", "register", "make_observer",
           "available_observers", "compiled_classes", "compiled_form"]


class ObserverCfg(Strict):
    """An observer by registry name with its gains."""

    name: str
    params: dict[str, Any] = Field(default_factory=dict)


@runtime_checkable
class Observer(Protocol):
    """Disturbance observer over a batch of B runs.

    Protocol (docs/design.md §4):
        reset(state0, terms0): start from the state at t = 0; the estimate is then zero.
        update(state, tau_applied, terms, dt): advance one control period and return the τ_dist
            estimate, shape (B, n) [N·m]. ``tau_applied`` is the torque that acted over the
            period that just ended; ``terms`` are the estimate model's terms at ``state``.
    """

    def reset(self, state0: State, terms0: DynamicsTerms) -> None:
        """Re-initialise the observer at the state ``state0``."""
        ...

    def update(
        self, state: State, tau_applied: np.ndarray, terms: DynamicsTerms, dt: float
    ) -> np.ndarray:
        """Advance one period and return the τ_dist estimate (B, n) [N·m]."""
        ...


class CompiledObserver:
    """The Python form of an observer written as model + state + step (docs/design.md §6).

    :meth:`reset` checks the batch, restarts the period's inputs (``self._acc``, a
    :class:`~phantom_ctrl.observers.acceleration.ModelAcceleration`) and calls the class's
    ``start(q, v, terms0)``, which takes the loop's own initial state (``compiled_state``);
    :meth:`update` checks its inputs, forms every run's
    :data:`~phantom_ctrl.observers.acceleration.ObserverInput` (as the loop does once per
    period) and calls the class's ``advance(x, dt)``, which runs the compiled step over the
    batch and returns τ̂_dist (B, n) [N·m]. ``self._dt`` is the period of the previous update
    (None before the first) while ``advance`` runs.
    """

    n: int
    _acc: Any
    _batch: int | None
    _dt: float | None

    def start(self, q: np.ndarray, v: np.ndarray, terms0: DynamicsTerms) -> None:
        """Take the state at t = 0 (q, v (B, n), C-contiguous)."""
        raise NotImplementedError

    def advance(self, x: Any, dt: float) -> np.ndarray:
        """τ̂_dist (B, n) [N·m] after one period of dt [s] with the inputs ``x``."""
        raise NotImplementedError

    def reset(self, state0: State, terms0: DynamicsTerms) -> None:
        """Start at t = 0 (the estimate is then zero)."""
        from phantom_ctrl.observers.conformance import check_reset

        self._batch = check_reset(state0, terms0, self.n)
        self._acc.reset(terms0)
        self._dt = None
        q, v = (np.ascontiguousarray(a, dtype=float) for a in (state0.q, state0.v))
        self.start(q, v, terms0)

    def update(
        self, state: State, tau_applied: np.ndarray, terms: DynamicsTerms, dt: float
    ) -> np.ndarray:
        """Advance one period and return τ̂_dist (B, n) [N·m] (read-only copy)."""
        from phantom_ctrl.observers.conformance import check_update, frozen

        tau = check_update(state, tau_applied, terms, dt, self._batch)
        hat = self.advance(self._acc.inputs(state, tau, terms, dt), dt)
        self._dt = dt
        return frozen(hat)


_REGISTRY: dict[str, Callable[..., Observer]] = {}

def compiled_classes() -> tuple[Any, ...]:
    """The registered classes with a compiled form, in registration order.

    A class has one when it declares ``compiled_update`` (its update of one run inside the
    compiled loop, :mod:`phantom_ctrl.sim.core.kernel_observers`) with ``compiled_parameters``,
    ``compiled_absent`` (the parameters' names, with placeholder values) and
    ``compiled_state``; the loop's bundles and its dispatch are assembled from this tuple, so
    a new observer module needs no other edit. A run passes None for the parameters and state
    of the observers it does not have.
    """
    _load_builtin()
    classes: list[Any] = []
    for c in _REGISTRY.values():
        if isinstance(c, type) and "compiled_update" in c.__dict__ and c not in classes:
            classes.append(c)
    return tuple(classes)


def compiled_form(observer: Any) -> Any:
    """The class whose compiled update runs ``observer`` in the loop, or None.

    A subclass inherits its parent's compiled form unless it overrides ``update`` or
    ``advance`` (then its own Python update is what runs, on the NumPy engine) or gives a
    ``not_compiled`` reason.
    """
    cls = compiled_owner(observer, "compiled_update", ("update", "advance"))
    return None if getattr(observer, "not_compiled", None) else cls


def register(name: str) -> Callable[[Callable[..., Observer]], Callable[..., Observer]]:
    """Class decorator that registers an observer factory under ``name``."""

    def deco(factory: Callable[..., Observer]) -> Callable[..., Observer]:
        _REGISTRY[name] = factory
        return factory

    return deco


def available_observers() -> tuple[str, ...]:
    """Names of every registered observer."""
    _load_builtin()
    return tuple(sorted(_REGISTRY))


def make_observer(name: str, n: int, **params: Any) -> Observer:
    """Build a registered observer by name.

    Args:
        name: Registry name (``ndob``, ``gmo``, ``eso``, ``eso_position``, ``dkf``, ``smo``).
        n: Number of actuated joints.
        **params: Gains, passed to the observer's constructor.

    Raises:
        ConfigError: If the name is unknown or a parameter is not accepted.
    """
    _load_builtin()
    if name not in _REGISTRY:
        raise ConfigError(f"unknown observer {name!r}; available: {', '.join(sorted(_REGISTRY))}")
    try:
        return _REGISTRY[name](n=n, **params)
    except TypeError as exc:
        raise ConfigError(f"observer {name!r}: {exc}") from None


def _load_builtin() -> None:
    # Importing the package's modules runs their @register decorators; deferred (not at
    # import of this module) to avoid import cycles. Every module of the package is loaded,
    # so a new observer module registers itself without being listed anywhere.
    import importlib
    import pkgutil

    import phantom_ctrl.observers as package

    for info in pkgutil.iter_modules(package.__path__):
        importlib.import_module(f"{package.__name__}.{info.name}")
