"""Validation of task-space gain matrices."""

from __future__ import annotations

import numpy as np

from phantom_ctrl.errors import GainError
from phantom_ctrl.model.terms import numeric

__all__ = ["task_gain"]


def task_gain(value: float | np.ndarray, name: str, dim: int = 3) -> np.ndarray:
    """Turn a scalar, diagonal or full gain into a (dim, dim) symmetric PSD matrix.

    Raises:
        GainError: On a wrong shape, a non-finite, negative or non-symmetric gain.
    """
    a = numeric(value, name)
    if a.ndim == 0:
        a = a * np.eye(dim)
    elif a.ndim == 1 and a.shape == (dim,):
        a = np.diag(a)
    elif a.shape != (dim, dim):
        raise GainError(f"{name} must be a scalar, ({dim},) or ({dim}, {dim}), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise GainError(f"{name} contains NaN or inf")
    if not np.allclose(a, a.T) or np.linalg.eigvalsh(a).min() < 0:
        raise GainError(f"{name} must be symmetric positive semi-definite, got {a.tolist()}")
    a.setflags(write=False)
    return a
