"""Batched solves with the task Jacobian: exact for square J, damped least squares otherwise."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["solve_batch", "solve_jacobian", "singular_damping", "DEFAULT_SINGULAR_DAMPING"]

#: λ [m] of the damped least-squares J⁻¹ of a non-square J when none is configured.
DEFAULT_SINGULAR_DAMPING = 1e-2

try:  # the gufunc behind np.linalg.solve, without its per-call wrapper (docs/design.md §6)
    from numpy.linalg import _umath_linalg

    _solve1: Any = _umath_linalg.solve1
except (ImportError, AttributeError):  # pragma: no cover - other numpy layouts
    _solve1 = None


def solve_batch(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Solve A x = b for stacks A (B, n, n), b (B, n) with LAPACK ``gesv``, as np.linalg.solve.

    The same routine as ``np.linalg.solve(A, b[..., None])[..., 0]`` (bit-identical results)
    called without the wrapper's type and error-state handling: a singular A gives NaN (the
    simulation's divergence check reports it) instead of LinAlgError. float64 inputs only.
    """
    if _solve1 is None or A.dtype != np.float64 or b.dtype != np.float64:
        return np.linalg.solve(A, b[..., None])[..., 0]
    return _solve1(A, b, signature="dd->d")


def singular_damping(given: float | None, n: int, m: int = 3) -> float:
    """λ [m] of the J⁻¹ of an m × n task Jacobian: ``given``, or the default.

    The default is 0 (the exact solve) for a square J and :data:`DEFAULT_SINGULAR_DAMPING`
    otherwise; the impedance law, its lowering and the start checks all ask here.
    """
    if given is not None:
        return float(given)
    return 0.0 if m == n else DEFAULT_SINGULAR_DAMPING


def solve_jacobian(J: np.ndarray, rhs: np.ndarray, damping: float = 0.0) -> np.ndarray:
    """Solve J q̇ = rhs for each run.

    Args:
        J: Task Jacobians, shape (B, m, n).
        rhs: Right-hand sides, shape (B, m).
        damping: λ of the damped least-squares solution Jᵀ(JJᵀ + λ²I)⁻¹ rhs; with 0 and a
            square J the exact solve is used.

    Returns:
        Joint-space solution, shape (B, n).
    """
    B, m, n = J.shape
    if m == n and damping == 0.0:
        return solve_batch(J, rhs)
    JJt = J @ J.transpose(0, 2, 1) + (damping**2) * np.eye(m)
    y = solve_batch(JJt, rhs)
    return (J.transpose(0, 2, 1) @ y[..., None])[..., 0]
