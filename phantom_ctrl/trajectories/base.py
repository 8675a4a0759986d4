"""The Trajectory protocol and the Reference bundle it produces."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

__all__ = ["Reference", "Trajectory"]


@dataclass(frozen=True)
class Reference:
    """Desired motion sampled at one or many instants, for B runs.

    Exactly one space is filled: task space (x, xdot, xddot) or joint space (q, v, a). Joint-space
    references are mapped to task space by the engine with fk, J and J̇ of the robot model.

    Attributes:
        space: ``"task"`` or ``"joint"``.
        pos: Desired position, shape (..., B, 3) [m] or (..., B, n) [rad].
        vel: Desired velocity [m/s] or [rad/s], same shape.
        acc: Desired acceleration [m/s²] or [rad/s²], same shape.
    """

    space: str
    pos: np.ndarray
    vel: np.ndarray
    acc: np.ndarray


@runtime_checkable
class Trajectory(Protocol):
    """A reference motion for B runs.

    ``sample(t)`` takes a 1-D array of times [s], shape (K,), and returns a Reference whose
    arrays have shape (K, B, d). The engine samples the whole horizon once before the loop.
    """

    def sample(self, t: np.ndarray) -> Reference:
        """Sample the reference at the times ``t`` [s]."""
        ...
