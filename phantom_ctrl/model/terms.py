"""Per-step bundles of dynamics terms, batched over runs."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from phantom_ctrl.errors import GainError, NonFiniteError, ShapeError

__all__ = ["numeric", "DynamicsTerms", "State", "readonly", "as_batch"]


def readonly(a: np.ndarray) -> np.ndarray:
    """Return ``a`` flagged read-only (no copy)."""
    a.setflags(write=False)
    return a


def numeric(value: Any, name: str) -> np.ndarray:
    """``value`` as a float array, or a GainError naming ``name`` (text, ragged lists, None).

    Raises:
        GainError: The value is not a number or a (nested) list of numbers of one shape.
    """
    if np.iscomplexobj(value):
        raise GainError(f"{name} must be real, got a complex value")
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise GainError(f"{name} must be a number or a list of numbers, got {value!r}") from None


def as_batch(a: np.ndarray | list[float], n: int, name: str) -> np.ndarray:
    """Validate and promote an array to the batch shape (B, n).

    Args:
        a: Array of shape (n,) or (B, n).
        n: Expected trailing dimension.
        name: Name used in the error message.

    Returns:
        A float64 array of shape (B, n).

    Raises:
        ShapeError: On a wrong shape.
        NonFiniteError: On NaN/inf entries or a complex array.
    """
    if np.iscomplexobj(a):
        raise NonFiniteError(f"{name} must be real, got a complex array")
    arr = np.asarray(a, dtype=float)
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != n:
        raise ShapeError(f"{name} must have shape ({n},) or (B, {n}), got {np.shape(a)}")
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise NonFiniteError(f"{name} contains NaN or inf (first at index {tuple(bad.tolist())})")
    return arr


@dataclass(frozen=True)
class DynamicsTerms:
    """Dynamics and kinematics terms for a batch of B states, in actuated coordinates.

    Attributes:
        M: Inertia matrix, shape (B, n, n) [kg·m²].
        Cv: Coriolis/centrifugal torque C(q, v)·v, shape (B, n) [N·m].
        g: Gravity torque, shape (B, n) [N·m].
        J: End-effector position Jacobian in the task frame, shape (B, 3, n) [m/rad].
        Jdot_v: J̇(q, v)·v, shape (B, 3) [m/s²].
        x: End-effector position in the task frame, shape (B, 3) [m].
        xdot: End-effector velocity in the task frame, shape (B, 3) [m/s].
        C: Christoffel-consistent Coriolis matrix, shape (B, n, n), or None if not computed.
    """

    M: np.ndarray
    Cv: np.ndarray
    g: np.ndarray
    J: np.ndarray
    Jdot_v: np.ndarray
    x: np.ndarray
    xdot: np.ndarray
    C: np.ndarray | None = None

    @property
    def batch(self) -> int:
        """Number of runs B in the bundle."""
        return int(self.Cv.shape[0])

    @property
    def nv(self) -> int:
        """Number of actuated coordinates n."""
        return int(self.Cv.shape[1])


@dataclass(frozen=True)
class State:
    """Measured state of B runs at one control instant.

    Attributes:
        t: Time [s].
        q: Actuated joint positions, shape (B, n) [rad].
        v: Actuated joint velocities, shape (B, n) [rad/s].
    """

    t: float
    q: np.ndarray
    v: np.ndarray
