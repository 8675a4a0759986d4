"""Reaction: on a detected collision, stop following the reference and float.

:class:`ReactiveController` wraps a controller. Every period it forms the residual (the
observer's τ̂, minus the learned NN(x, ẋ) when a model is given), feeds the online detector,
and after the first alarm commands only gravity compensation and joint damping,
τ = ĝ(q) − D q̇ (the estimate model's ĝ), so the arm yields to the contact. It needs the
controller's own state in the loop, so it runs on the NumPy engine (``sim.engine: numpy``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from phantom_ctrl.controllers.base import Controller, TaskReference
from phantom_ctrl.controllers.compensation import predict_internal
from phantom_ctrl.detection.detector import Detection, Detector
from phantom_ctrl.model.terms import DynamicsTerms, State
from phantom_ctrl.observers.base import Observer

__all__ = ["Tap", "ReactiveController"]


class Tap:
    """An observer that passes through to another and keeps its last estimate (B, n) [N·m]."""

    def __init__(self, observer: Observer):
        self.observer = observer
        self.last: np.ndarray | None = None

    def reset(self, state0: State, terms0: DynamicsTerms) -> None:
        """Reset the wrapped observer; the estimate is zero."""
        self.observer.reset(state0, terms0)
        self.last = np.zeros_like(state0.q)

    def update(self, state: State, tau_applied: np.ndarray, terms: DynamicsTerms,
               dt: float) -> np.ndarray:
        """Update the wrapped observer and remember its estimate."""
        self.last = self.observer.update(state, tau_applied, terms, dt)
        return self.last


class ReactiveController:
    """A controller that switches to gravity compensation + damping on detection (B = 1).

    Args:
        inner: The nominal controller.
        tap: The observer tap the simulation updates (its estimate is the residual source).
        detector: Online detector on the residual.
        damping: Joint damping D (n,) [N·m·s/rad] of the safe mode.
        model: Learned τ_int model (residual τ̂ − NN(x, ẋ)), or None (observer alone).
        enabled: False runs the inner controller throughout (still recording alarms).
        arm_after: The detector is fed from this time on [s] (past the start-up transient).
    """

    def __init__(self, inner: Controller, tap: Tap, detector: Detector, damping: np.ndarray,
                 model: Any = None, enabled: bool = True, arm_after: float = 0.0):
        self.inner, self.tap, self.detector, self.model = inner, tap, detector, model
        self.damping = np.asarray(damping, dtype=float)
        self.enabled, self.arm_after = bool(enabled), float(arm_after)
        self.detection: Detection | None = None

    def reset(self, state0: State) -> None:
        """Reset the inner controller and the detector; the nominal mode is active."""
        self.inner.reset(state0)
        self.detector.reset()
        self.detection = None

    def compute(self, state: State, reference: TaskReference, terms: DynamicsTerms) -> np.ndarray:
        """The inner controller's torque until the first alarm, then ĝ − D q̇ [N·m]."""
        if self.detection is None and self.tap.last is not None and state.t >= self.arm_after:
            r = self.tap.last if self.model is None else self.tap.last - predict_internal(
                self.model, state, terms)
            self.detection = self.detector.step(state.t, r[0])
        if self.detection is not None and self.enabled:
            return terms.g - self.damping * state.v
        return self.inner.compute(state, reference, terms)
