"""The Controller protocol (the config sections are beside each controller)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from phantom_ctrl.model.terms import DynamicsTerms, State

__all__ = ["Controller", "TaskReference"]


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
