"""The Controller protocol."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, Protocol, runtime_checkable

import numpy as np
from pydantic import Field

from phantom_ctrl.components import Gain, Strict
from phantom_ctrl.controllers.null_space import NullSpaceCfg
from phantom_ctrl.model.terms import DynamicsTerms, State

__all__ = ["ControllerCfg", "Controller", "TaskReference"]


class ControllerCfg(Strict):
    """Impedance (Eq. 3) or PD with gravity compensation (Eq. 4); K_m [N/m], D_m [N·s/m].

    ``singular_damping`` λ [m] of the damped least-squares J⁻¹ (None: exact for a square J,
    1e-2 m otherwise); ``null_space``: posture damping/stiffness for 6/7-DOF arms.
    """

    type: Literal["impedance", "pd_gravity"] = "impedance"
    stiffness: Gain = 7.5
    damping: Gain | None = None
    singular_damping: float | None = Field(None, ge=0)
    null_space: NullSpaceCfg | None = None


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
