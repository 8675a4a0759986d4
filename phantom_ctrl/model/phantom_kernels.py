"""The PHANToM closed form as compiled (Numba) kernels: one source for every fast path.

:class:`~phantom_ctrl.model.phantom_analytic.PhantomAnalyticModel` calls the batch functions
here, and the compiled simulation loop (:mod:`phantom_ctrl.sim.core.kernel`) calls the per-state
functions inside its 1 kHz loop, so both evaluate the same expressions.

Parameters ``p`` (10,) are, in order, A0, A2, A3, K, M22, M33 [kg·m²], kg2, kg3 [N·m], l1,
l2 [m] (:class:`~phantom_ctrl.model.phantom_analytic.PhantomParameters`). Closed form
(docs/phantom-model.md §2, §4), θ = (θ1, θ2, θ3)::

    M11 = A0 + A2 cos 2θ2 + A3 cos 2θ3 + K cos θ2 sin θ3,  M22, M33 constant,
    M23 = −(K/2) sin(θ2 − θ3),  g2 = kg2 cos θ2,  g3 = kg3 sin θ3,
    r = l1 cos θ2 + l2 sin θ3,  x = (sin θ1 r, l2 − l2 cos θ3 + l1 sin θ2, −l1 + cos θ1 r).

Compilation happens at the first call (cached on disk by Numba), never at import.
"""

from __future__ import annotations

import math

import numpy as np

from phantom_ctrl.jit import njit

__all__ = ["kinematics", "dynamics", "kinematics_batch", "terms_batch"]


@njit(cache=True, _nrt=False)
def kinematics(p, q, v, x, J, Jdv, xd):  # pragma: no cover - compiled
    """X [m], J [m/rad], J̇ v [m/s²] and ẋ = J v [m/s] of one state, written into the outputs."""
    l1, l2 = p[8], p[9]
    s1, c1 = math.sin(q[0]), math.cos(q[0])
    s2, c2 = math.sin(q[1]), math.cos(q[1])
    s3, c3 = math.sin(q[2]), math.cos(q[2])
    w1, w2, w3 = v[0], v[1], v[2]
    r = l1 * c2 + l2 * s3
    rd = -l1 * s2 * w2 + l2 * c3 * w3
    rdd = -l1 * c2 * w2 * w2 - l2 * s3 * w3 * w3  # at zero joint acceleration
    x[0], x[1], x[2] = s1 * r, l2 - l2 * c3 + l1 * s2, -l1 + c1 * r
    J[0, 0], J[0, 1], J[0, 2] = c1 * r, -l1 * s1 * s2, l2 * s1 * c3
    J[1, 0], J[1, 1], J[1, 2] = 0.0, l1 * c2, l2 * s3
    J[2, 0], J[2, 1], J[2, 2] = -s1 * r, -l1 * c1 * s2, l2 * c1 * c3
    Jdv[0] = -s1 * w1 * w1 * r + 2 * c1 * w1 * rd + s1 * rdd
    Jdv[1] = l2 * c3 * w3 * w3 - l1 * s2 * w2 * w2
    Jdv[2] = -c1 * w1 * w1 * r - 2 * s1 * w1 * rd + c1 * rdd
    for i in range(3):
        xd[i] = J[i, 0] * w1 + J[i, 1] * w2 + J[i, 2] * w3


@njit(cache=True, _nrt=False)
def dynamics(p, q, v, M, Cv, g):  # pragma: no cover - compiled
    """M [kg·m²], C(q, v) v and g [N·m] of one state, written into the outputs."""
    A0, A2, A3, K, M22, M33, kg2, kg3 = p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7]
    t2, t3 = q[1], q[2]
    w1, w2, w3 = v[0], v[1], v[2]
    s23, c23 = math.sin(t2 - t3), math.cos(t2 - t3)
    M[0, 0] = A0 + A2 * math.cos(2 * t2) + A3 * math.cos(2 * t3) + K * math.cos(t2) * math.sin(t3)
    M[0, 1] = M[0, 2] = M[1, 0] = M[2, 0] = 0.0
    M[1, 1], M[2, 2] = M22, M33
    M[1, 2] = M[2, 1] = -0.5 * K * s23
    # C v from the Christoffel symbols of M (docs/phantom-model.md §4.2), X2 = 8 A2, X3 = −8 A3
    a = -(8 * A2 * math.sin(2 * t2) + 4 * K * math.sin(t2) * math.sin(t3)) / 8
    b = (4 * K * math.cos(t2) * math.cos(t3) - 8 * A3 * math.sin(2 * t3)) / 8
    h = 0.5 * K * c23
    Cv[0] = 2 * a * w1 * w2 + 2 * b * w1 * w3
    Cv[1] = -a * w1 * w1 + h * w3 * w3
    Cv[2] = -b * w1 * w1 - h * w2 * w2
    g[0], g[1], g[2] = 0.0, kg2 * math.cos(t2), kg3 * math.sin(t3)


def kinematics_batch(p, Q, V):
    """X (B, 3), J (B, 3, 3), J̇ v (B, 3), ẋ (B, 3) for the states (B, 3).

    The outputs are allocated here, in Python: a compiled allocation costs the first
    compilation its allocator's own compilation.
    """
    B = Q.shape[0]
    out = (np.empty((B, 3)), np.empty((B, 3, 3)), np.empty((B, 3)), np.empty((B, 3)))
    _kinematics_into(p, Q, V, *out)
    return out


@njit(cache=True, _nrt=False)
def _kinematics_into(p, Q, V, x, J, Jdv, xd):  # pragma: no cover - compiled
    """:func:`kinematics` of each state into the given outputs."""
    for b in range(Q.shape[0]):
        kinematics(p, Q[b], V[b], x[b], J[b], Jdv[b], xd[b])


def terms_batch(p, Q, V):
    """M, C v, g and the kinematics of :func:`kinematics_batch` for the states (B, 3)."""
    B = Q.shape[0]
    dyn = (np.empty((B, 3, 3)), np.empty((B, 3)), np.empty((B, 3)))
    _dynamics_into(p, Q, V, *dyn)
    return dyn + kinematics_batch(p, Q, V)


@njit(cache=True, _nrt=False)
def _dynamics_into(p, Q, V, M, Cv, g):  # pragma: no cover - compiled
    """:func:`dynamics` of each state into the given outputs."""
    for b in range(Q.shape[0]):
        dynamics(p, Q[b], V[b], M[b], Cv[b], g[b])
