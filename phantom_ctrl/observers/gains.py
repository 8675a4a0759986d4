"""Validation of observer gains: positive diagonal gains and positive-definite gain matrices."""

from __future__ import annotations

import numpy as np

from phantom_ctrl.errors import GainError
from phantom_ctrl.model.terms import numeric

__all__ = ["positive_diagonal", "positive_definite", "nonnegative_diagonal"]


def _as_diagonal(value: float | np.ndarray, n: int, name: str) -> np.ndarray:
    arr = numeric(value, name)
    if arr.ndim == 0:
        diag = np.full(n, float(arr))
    elif arr.shape == (n,):
        diag = arr.copy()
    elif arr.shape == (n, n):
        diag = np.diag(arr).copy()
        if np.any(arr - np.diag(diag) != 0.0):
            raise GainError(f"{name} must be diagonal, got off-diagonal entries")
    else:
        raise GainError(f"{name} must be a scalar, ({n},) or ({n}, {n}), got shape {arr.shape}")
    if not np.all(np.isfinite(diag)):
        raise GainError(f"{name} contains NaN or inf")
    return diag


def positive_diagonal(value: float | np.ndarray, n: int, name: str) -> np.ndarray:
    """Validate a diagonal gain given as a scalar, an (n,) vector or a diagonal (n, n) matrix.

    Args:
        value: The gain.
        n: Number of joints.
        name: Parameter name used in the error message.

    Returns:
        The diagonal, shape (n,), every entry > 0.

    Raises:
        GainError: On a wrong shape, off-diagonal entries, non-finite or non-positive entries.
    """
    diag = _as_diagonal(value, n, name)
    if np.any(diag <= 0.0):
        raise GainError(f"{name} must be > 0, got {diag.tolist()}")
    return diag


def nonnegative_diagonal(value: float | np.ndarray, n: int, name: str) -> np.ndarray:
    """Like :func:`positive_diagonal` but allows zeros (e.g. a process-noise variance)."""
    diag = _as_diagonal(value, n, name)
    if np.any(diag < 0.0):
        raise GainError(f"{name} must be >= 0, got {diag.tolist()}")
    return diag


def positive_definite(
    value: float | np.ndarray, n: int, name: str, symmetric: bool = False
) -> np.ndarray:
    """Validate a gain matrix whose symmetric part is positive definite.

    Args:
        value: A scalar (times I), an (n,) diagonal or an (n, n) matrix.
        n: Number of joints.
        name: Parameter name used in the error message.
        symmetric: Also require the matrix itself to be symmetric.

    Returns:
        The matrix, shape (n, n).

    Raises:
        GainError: On a wrong shape, non-finite entries, asymmetry (if required) or a symmetric
            part that is not positive definite.
    """
    arr = numeric(value, name)
    if arr.ndim < 2:
        mat = np.diag(positive_diagonal(arr, n, name))
    elif arr.shape == (n, n):
        mat = arr.copy()
    else:
        raise GainError(f"{name} must be a scalar, ({n},) or ({n}, {n}), got shape {arr.shape}")
    if not np.all(np.isfinite(mat)):
        raise GainError(f"{name} contains NaN or inf")
    if symmetric and not np.allclose(mat, mat.T, rtol=1e-12, atol=0.0):
        raise GainError(f"{name} must be symmetric")
    if np.min(np.linalg.eigvalsh(0.5 * (mat + mat.T))) <= 0.0:
        raise GainError(f"{name} must be positive definite (its symmetric part)")
    return mat
