"""Small dense linear algebra for compiled steps, for any size (solves, inverses, products).

Written out as loops so that they compile to a few instructions inside the components' steps
and the 1 kHz loop (:mod:`phantom_ctrl.sim.core.kernel`). Scratch arrays are passed in: nothing here
allocates (compiled without Numba's reference counting, as every per-period step).
"""

from __future__ import annotations

import math

from phantom_ctrl.jit import njit

__all__ = ["solve", "inverse", "matvec", "tmatvec", "matmul", "gram", "damped_transpose_solve",
           "smallest_eigenvalue3", "block", "INTERNAL"]

#: Options of compiled functions that only compiled code calls: no Python entry point is
#: generated for them, which for the loop's large argument bundles saves seconds of compilation.
INTERNAL = dict(no_cpython_wrapper=True, no_cfunc_wrapper=True, error_model="numpy")


@njit(cache=True, _nrt=False, inline="always")
def block(a, rows, cols):  # pragma: no cover - compiled
    """The first rows·cols entries of the C-contiguous scratch ``a`` as a (rows, cols) matrix.

    A block ``a[:rows, :cols]`` is strided, which Numba types as another array: every step it
    is passed to would be compiled a second time. This view is C-contiguous.
    """
    return a.reshape(a.size)[:rows * cols].reshape((rows, cols))


@njit(cache=True, _nrt=False, error_model="numpy")
def solve(A, r, out, a):  # pragma: no cover - compiled
    """Solve A out = r for a square A (n, n) (LU with partial pivoting, as LAPACK gesv).

    ``a`` is (≥ n, ≥ n + 1) scratch; ``out`` may be ``r``. A singular A gives inf or NaN (as
    NumPy's solve), which the loop's divergence check reports, never an exception.
    """
    n = A.shape[0]
    for i in range(n):
        for j in range(n):
            a[i, j] = A[i, j]
        a[i, n] = r[i]
    for c in range(n):
        piv = c
        for i in range(c + 1, n):
            if abs(a[i, c]) > abs(a[piv, c]):
                piv = i
        if piv != c:
            for j in range(n + 1):
                a[c, j], a[piv, j] = a[piv, j], a[c, j]
        for i in range(c + 1, n):
            f = a[i, c] / a[c, c]
            for j in range(c + 1, n + 1):
                a[i, j] -= f * a[c, j]
    for i in range(n - 1, -1, -1):
        s = a[i, n]
        for j in range(i + 1, n):
            s -= a[i, j] * out[j]
        out[i] = s / a[i, i]


@njit(cache=True, _nrt=False, error_model="numpy")
def inverse(A, out, a):  # pragma: no cover - compiled
    """Out = A⁻¹ for a square A (n, n) (Gauss–Jordan with partial pivoting); a: (n, 2n) scratch."""
    n = A.shape[0]
    for i in range(n):
        for j in range(n):
            a[i, j] = A[i, j]
            a[i, n + j] = 1.0 if i == j else 0.0
    for c in range(n):
        piv = c
        for i in range(c + 1, n):
            if abs(a[i, c]) > abs(a[piv, c]):
                piv = i
        if piv != c:
            for j in range(2 * n):
                a[c, j], a[piv, j] = a[piv, j], a[c, j]
        d = 1.0 / a[c, c]
        for j in range(2 * n):
            a[c, j] *= d
        for i in range(n):
            if i != c:
                f = a[i, c]
                if f != 0.0:
                    for j in range(c, 2 * n):
                        a[i, j] -= f * a[c, j]
    for i in range(n):
        for j in range(n):
            out[i, j] = a[i, n + j]


@njit(cache=True, _nrt=False)
def matvec(A, x, out):  # pragma: no cover - compiled
    """The product out = A x for any small A (m, n)."""
    for i in range(A.shape[0]):
        s = 0.0
        for j in range(A.shape[1]):
            s += A[i, j] * x[j]
        out[i] = s


@njit(cache=True, _nrt=False)
def tmatvec(A, x, out):  # pragma: no cover - compiled
    """The product out = Aᵀ x for any small A (m, n) (e.g. Jᵀ F)."""
    for j in range(A.shape[1]):
        s = 0.0
        for i in range(A.shape[0]):
            s += A[i, j] * x[i]
        out[j] = s


@njit(cache=True, _nrt=False)
def matmul(A, B, out, transpose_b):  # pragma: no cover - compiled
    """The product out = A B, or A Bᵀ with ``transpose_b``, for small square matrices."""
    n = A.shape[0]
    for i in range(n):
        for j in range(n):
            s = 0.0
            for m in range(n):
                s += A[i, m] * (B[j, m] if transpose_b else B[m, j])
            out[i, j] = s


# inlined where it is called: at LLVM level 1 a call of it from three places of one period
# stays a call (docs/design.md §6 has what that cost)
@njit(cache=True, _nrt=False, inline="always")
def gram(J, K, diag, out):  # pragma: no cover - compiled
    """The product J Kᵀ + diag·I into out, J and K (m, n) (e.g. the damped J Jᵀ + λ² I)."""
    m, n = J.shape
    for r in range(m):
        for c in range(m):
            s = 0.0
            for k in range(n):
                s += J[r, k] * K[c, k]
            out[r, c] = s + (diag if r == c else 0.0)


@njit(cache=True, _nrt=False)
def damped_transpose_solve(J, tau, lam2, F, A, w, lu):  # pragma: no cover - compiled
    """F (m,) with (J Jᵀ + λ² I) F = J τ: the damped least-squares solution of Jᵀ F = τ.

    J is (m, n); with λ² = 0 and full row rank it is the least-squares solution (exact for a
    square J). Scratch: A (m, m), w (m,), lu as :func:`solve` takes it.
    """
    gram(J, J, lam2, A)
    matvec(J, tau, w)
    solve(A, w, F, lu)


@njit(cache=True, _nrt=False)
def smallest_eigenvalue3(A):  # pragma: no cover - compiled
    """The smallest eigenvalue of a symmetric 3 × 3 matrix (closed form, Smith 1961)."""
    p1 = A[0, 1] * A[0, 1] + A[0, 2] * A[0, 2] + A[1, 2] * A[1, 2]
    q = (A[0, 0] + A[1, 1] + A[2, 2]) / 3.0
    d0, d1, d2 = A[0, 0] - q, A[1, 1] - q, A[2, 2] - q
    p2 = d0 * d0 + d1 * d1 + d2 * d2 + 2.0 * p1
    if p2 <= 0.0:
        return q  # a multiple of I
    p = math.sqrt(p2 / 6.0)
    b00, b11, b22 = d0 / p, d1 / p, d2 / p
    b01, b02, b12 = A[0, 1] / p, A[0, 2] / p, A[1, 2] / p
    r = 0.5 * (b00 * (b11 * b22 - b12 * b12) - b01 * (b01 * b22 - b12 * b02)
               + b02 * (b01 * b12 - b11 * b02))
    phi = math.acos(min(max(r, -1.0), 1.0)) / 3.0
    return q + 2.0 * p * math.cos(phi + 2.0 * math.pi / 3.0)
