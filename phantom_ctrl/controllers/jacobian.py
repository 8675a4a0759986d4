"""Batched solves with the task Jacobian: exact for square J, damped least squares otherwise."""

from __future__ import annotations

import numpy as np

__all__ = ["solve_jacobian"]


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
        return np.linalg.solve(J, rhs[..., None])[..., 0]
    JJt = J @ J.transpose(0, 2, 1) + (damping**2) * np.eye(m)
    y = np.linalg.solve(JJt, rhs[..., None])
    return (J.transpose(0, 2, 1) @ y)[..., 0]
