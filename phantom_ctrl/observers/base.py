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

from phantom_ctrl.components import Strict
from phantom_ctrl.errors import ConfigError
from phantom_ctrl.model.terms import DynamicsTerms, State

__all__ = ["ObserverCfg", "Observer", "register", "make_observer", "available_observers",
           "compiled_classes", "compiled_form"]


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


_REGISTRY: dict[str, Callable[..., Observer]] = {}

def compiled_classes() -> tuple[Any, ...]:
    """The registered classes with a compiled form, in registration order.

    A class has one when it declares ``compiled_update`` (its update of one run inside the
    compiled loop, :mod:`phantom_ctrl.sim.kernel_observers`) with ``compiled_parameters``,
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

    A subclass inherits its parent's compiled form unless it overrides ``update`` (then its
    own Python update is what runs, on the NumPy engine) or gives a ``not_compiled`` reason.
    """
    for cls in type(observer).__mro__:
        if "compiled_update" in cls.__dict__:
            if type(observer).update is not getattr(cls, "update", None):
                return None
            return None if getattr(observer, "not_compiled", None) else cls
    return None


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
