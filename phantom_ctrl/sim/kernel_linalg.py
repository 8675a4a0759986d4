"""Small dense linear algebra for the compiled loop (3 × 3 solves, matrix-vector products).

Written out as loops so that they compile to a few instructions inside the 1 kHz kernel
(:mod:`phantom_ctrl.sim.kernel`, :mod:`phantom_ctrl.sim.kernel_observers`).
"""

from __future__ import annotations

from numba import njit

__all__ = ["solve3", "matvec3", "tmatvec3", "matvec", "matmul"]


@njit(cache=True)
def solve3(A, r, out, a):  # pragma: no cover - compiled
    """Solve A out = r, A 3 × 3 (LU with partial pivoting, as LAPACK gesv); a: (3, 4) scratch."""
    for i in range(3):
        for j in range(3):
            a[i, j] = A[i, j]
        a[i, 3] = r[i]
    for c in range(3):
        piv = c
        for i in range(c + 1, 3):
            if abs(a[i, c]) > abs(a[piv, c]):
                piv = i
        if piv != c:
            for j in range(4):
                a[c, j], a[piv, j] = a[piv, j], a[c, j]
        for i in range(c + 1, 3):
            f = a[i, c] / a[c, c]
            for j in range(c + 1, 4):
                a[i, j] -= f * a[c, j]
    for i in range(2, -1, -1):
        s = a[i, 3]
        for j in range(i + 1, 3):
            s -= a[i, j] * out[j]
        out[i] = s / a[i, i]


@njit(cache=True)
def matvec3(A, x, out):  # pragma: no cover - compiled
    """The product out = A x for a 3 × 3 A."""
    for i in range(3):
        out[i] = A[i, 0] * x[0] + A[i, 1] * x[1] + A[i, 2] * x[2]


@njit(cache=True)
def tmatvec3(A, x, out):  # pragma: no cover - compiled
    """The product out = Aᵀ x (Jᵀ F)."""
    for i in range(3):
        out[i] = A[0, i] * x[0] + A[1, i] * x[1] + A[2, i] * x[2]


@njit(cache=True)
def matvec(A, x, out):  # pragma: no cover - compiled
    """The product out = A x for any small A (m, n)."""
    for i in range(A.shape[0]):
        s = 0.0
        for j in range(A.shape[1]):
            s += A[i, j] * x[j]
        out[i] = s


@njit(cache=True)
def matmul(A, B, out, transpose_b):  # pragma: no cover - compiled
    """The product out = A B, or A Bᵀ with ``transpose_b``, for small square matrices."""
    n = A.shape[0]
    for i in range(n):
        for j in range(n):
            s = 0.0
            for m in range(n):
                s += A[i, m] * (B[j, m] if transpose_b else B[m, j])
            out[i, j] = s
