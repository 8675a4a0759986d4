"""The compensation stage: what the controller subtracts, τ = τ_ctrl − τ̂.

Three choices (docs/design.md §3 step 4): nothing, an observer's lumped estimate τ̂_dist (the paper's
Condition 1), or a learned internal model NN(x, ẋ) ≈ τ_int (the paper's Condition 2; a model
with joint features takes [x, ẋ, q, q̇], :func:`~phantom_ctrl.learning.features.model_inputs`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Literal, Protocol, runtime_checkable

import numpy as np

from phantom_ctrl.components import Strict
from phantom_ctrl.errors import ConfigError
from phantom_ctrl.model.terms import DynamicsTerms, State

__all__ = ["CompensationCfg",
    "Compensator",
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
    """Returns the torque estimate (B, n) [N·m] that is subtracted from the control torque."""

    def torque(
        self, state: State, terms: DynamicsTerms, estimates: Mapping[str, np.ndarray]
    ) -> np.ndarray:
        """Compensation torque for the current period (``state`` and ``terms`` as measured)."""
        ...


class NoCompensation:
    """No compensation: τ = τ_ctrl."""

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
