"""The compensation stage: what the controller subtracts, τ = τ_ctrl − τ̂.

Three choices (docs/design.md §3 step 4): nothing, an observer's lumped estimate τ̂_dist (the paper's
Condition 1), or a learned internal model NN(x, ẋ) ≈ τ_int (the paper's Condition 2; a model
with joint features takes [x, ẋ, q, q̇], :func:`~phantom_ctrl.learning.features.model_inputs`).

The contract (:class:`Compensator`): ``torque`` for the NumPy engine, and for the compiled
loop ``compiled_source(observers)``, which names what the loop subtracts — one of the run's
observers' estimates (its index), the learned model's output, or nothing
(:class:`CompiledSource`) — or why it cannot (a string). A compensator without it runs on the
NumPy engine.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal, Protocol, runtime_checkable

import numpy as np

from phantom_ctrl.components import Strict, compiled_owner
from phantom_ctrl.errors import ConfigError
from phantom_ctrl.model.terms import DynamicsTerms, State

__all__ = ["CompensationCfg",
    "Compensator",
    "CompiledSource",
    "compiled_source",
    "NoCompensation",
    "ObserverCompensation",
    "LearnedCompensation",
    "task_features",
]


class CompensationCfg(Strict):
    """What the controller subtracts: none, an observer's lumped estimate, or a learned model."""

    source: Literal["none", "observer", "learned"] = "observer"
    observer: str = "ndob"
    model: str | None = None


def task_features(terms: DynamicsTerms) -> np.ndarray:
    """The learned model's default inputs [x, ẋ] (B, 6) in the task frame [m, m/s]."""
    return np.concatenate([terms.x, terms.xdot], axis=1)


@runtime_checkable
class Compensator(Protocol):
    """Returns the torque estimate (B, n) [N·m] that is subtracted from the control torque.

    For the compiled loop it may also define ``compiled_source(observers) -> CompiledSource |
    str`` (the module's docstring).
    """

    def torque(
        self, state: State, terms: DynamicsTerms, estimates: Mapping[str, np.ndarray]
    ) -> np.ndarray:
        """Compensation torque for the current period (``state`` and ``terms`` as measured)."""
        ...


@dataclass(frozen=True)
class CompiledSource:
    """What the compiled loop subtracts from the control torque.

    Attributes:
        observer: The index of the run's observer whose estimate is subtracted, or -1.
        learned: Whether the learned model's output is subtracted (with ``observer`` -1).
    """

    observer: int = -1
    learned: bool = False


def compiled_source(comp: Any, observers: Sequence[str]) -> CompiledSource | str:
    """``comp``'s :class:`CompiledSource` for a run with these observers, or why there is none.

    :func:`~phantom_ctrl.components.compiled_owner`'s rule: a subclass that overrides
    ``torque`` without a ``compiled_source`` of its own is not compiled.
    """
    source = getattr(comp, "compiled_source", None)
    if source is None or compiled_owner(comp, "compiled_source", ("torque",)) is None:
        return f"compensation {type(comp).__name__} is not compiled"
    return source(observers)


class NoCompensation:
    """No compensation: τ = τ_ctrl."""

    def compiled_source(self, observers: Sequence[str]) -> CompiledSource:
        """Nothing is subtracted."""
        return CompiledSource()

    def torque(
        self, state: State, terms: DynamicsTerms, estimates: Mapping[str, np.ndarray]
    ) -> np.ndarray:
        """Zero torque."""
        return np.zeros_like(terms.g)


class ObserverCompensation:
    """Subtract an observer's lumped estimate τ̂_dist (internal and external alike).

    Args:
        observer: Name of the observer whose estimate is used.
    """

    def __init__(self, observer: str = "ndob"):
        self.observer = observer

    def compiled_source(self, observers: Sequence[str]) -> CompiledSource | str:
        """The named observer's row, when the run has it."""
        if self.observer not in observers:
            return f"compensation observer {self.observer!r} is not among the run's observers"
        return CompiledSource(observer=list(observers).index(self.observer))

    def torque(
        self, state: State, terms: DynamicsTerms, estimates: Mapping[str, np.ndarray]
    ) -> np.ndarray:
        """The named observer's estimate of this period."""
        if self.observer not in estimates:
            raise ConfigError(
                f"compensation uses observer {self.observer!r}, which is not among the run's "
                f"observers ({', '.join(estimates) or 'none'})"
            )
        return estimates[self.observer]


class LearnedCompensation:
    """Subtract a learned internal-disturbance model NN(x, ẋ) ≈ τ_int.

    Args:
        model: A fitted regressor with ``predict(X)``, X = [x, ẋ] (B, 6) → (B, n) [N·m]
            (X = [x, ẋ, q, q̇] (B, 6 + 2n) for a model with joint features).
    """

    def __init__(self, model: Any):
        if not hasattr(model, "predict"):
            raise ConfigError("learned compensation needs a fitted regressor with predict()")
        self.model = model

    def compiled_source(self, observers: Sequence[str]) -> CompiledSource:
        """The learned model's output (the loop evaluates the model itself)."""
        return CompiledSource(learned=True)

    def torque(
        self, state: State, terms: DynamicsTerms, estimates: Mapping[str, np.ndarray]
    ) -> np.ndarray:
        """The model's prediction of τ_int at the current (measured) state."""
        return predict_internal(self.model, state, terms)


def predict_internal(
    model: Any, state: State, terms: DynamicsTerms, return_std: bool = False
) -> Any:
    """Predict τ_int (B, n) [N·m] at a state with a fitted regressor.

    The model is given :func:`~phantom_ctrl.learning.features.model_inputs`: [x, ẋ] of
    ``terms``, and with joint features also q, q̇ of ``state`` (the two of one state, as the
    controller sees it). With ``return_std`` (a model with a predictive std): also its std
    (B, n) [N·m].
    """
    from phantom_ctrl.learning.features import model_inputs

    X = model_inputs(model, terms.x, terms.xdot, state.q, state.v)
    shape = terms.g.shape
    if return_std:
        y, std = model.predict(X, return_std=True)
        return (np.asarray(y, dtype=float).reshape(shape),
                np.asarray(std, dtype=float).reshape(shape))
    return np.asarray(model.predict(X), dtype=float).reshape(shape)
