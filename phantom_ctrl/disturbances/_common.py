"""Shared helpers for disturbances: vector checks and the Jᵀ F map to joint torque."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from phantom_ctrl.errors import ConfigError, GainError, ShapeError

__all__ = ["as_vector3", "unit_vector", "nonnegative", "finite_scalar", "task_force_torque"]


def as_vector3(v: np.ndarray | Sequence[float], name: str) -> np.ndarray:
    """Validate a finite task-frame vector of shape (3,)."""
    arr = np.array(v, dtype=float)
    if arr.shape != (3,):
        raise ShapeError(f"{name} must have shape (3,), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ShapeError(f"{name} contains NaN or inf")
    return arr


def unit_vector(v: np.ndarray | Sequence[float], name: str) -> np.ndarray:
    """Validate a direction (3,) and normalise it to unit length.

    Raises:
        ShapeError: On a wrong shape or non-finite entries.
        ConfigError: If the vector has (near) zero length.
    """
    arr = as_vector3(v, name)
    norm = float(np.linalg.norm(arr))
    if norm < 1e-12:
        raise ConfigError(f"{name} must be a non-zero vector, got {arr.tolist()}")
    return arr / norm


def finite_scalar(value: float, name: str) -> float:
    """Validate a finite real scalar."""
    try:
        v = float(value)
    except (TypeError, ValueError) as err:
        raise ConfigError(f"{name} must be a real number, got {value!r}") from err
    if not np.isfinite(v):
        raise ConfigError(f"{name} must be finite, got {value!r}")
    return v


def nonnegative(value: float, name: str) -> float:
    """Validate a finite, non-negative physical parameter (stiffness, damping, mass)."""
    v = float(value)
    if not np.isfinite(v) or v < 0.0:
        raise GainError(f"{name} must be finite and >= 0, got {value!r}")
    return v


def task_force_torque(J: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Joint torque τ = Jᵀ F of an end-effector force.

    Args:
        J: Task-frame position Jacobian, shape (B, 3, n) [m/rad].
        F: Task-frame force, shape (3,) (same for all runs) or (B, 3) [N].

    Returns:
        Joint torque, shape (B, n) [N·m].
    """
    if F.ndim == 1:
        return F @ J
    return np.einsum("bjn,bj->bn", J, F)
