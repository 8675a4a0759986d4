"""The plant's step and its ground truth, once, for the compiled loop and the NumPy engine.

The true plant is M q̈ + C q̇ + g + τ_fric = τ + τ_ext + τ_int,src (docs/design.md, "one control
period"). :func:`acceleration` solves it for q̈; :func:`semi_implicit_euler` advances one
substep; :func:`internal_truth` forms the logged internal disturbance
τ_int = τ_int,src + (τ_applied − τ_cmd) − [τ_fric + ΔM q̈ + ΔS q̇ + Δg] with
Δ = nominal − estimate; :func:`payload_torque` is the external torque of a rigid payload,
−[(M − M_n) q̈ + (C q̇ − C_n q̇) + (g − g_n)], and :func:`force_from_torque` its task force.
The compiled loop (:mod:`phantom_ctrl.sim.core.kernel`) calls them per run; the NumPy engine
(:mod:`phantom_ctrl.sim.plant`, :mod:`phantom_ctrl.sim.engine`) through the ``*_batch``
wrappers, one run after another.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from phantom_ctrl.jit import njit
from phantom_ctrl.linalg import damped_transpose_solve, solve

__all__ = ["ModelTerms", "acceleration", "semi_implicit_euler", "internal_truth", "payload_torque",
           "force_from_torque", "acceleration_batch", "semi_implicit_euler_batch",
           "internal_truth_batch", "payload_torque_batch", "force_from_torque_batch"]

#: A model's M (n, n) [kg·m²], C q̇ (n,) and g (n,) [N·m] for one run, or for a batch with a
#: leading run axis (the plant's, the nominal robot's, or the estimate's M̂, Ŝq̇, ĝ).
ModelTerms = namedtuple("ModelTerms", "M Cv g")


@njit(cache=True, _nrt=False, inline="always")
def _run(terms, b):  # pragma: no cover - compiled
    """Run b's :data:`ModelTerms` of a batch's."""
    return ModelTerms(terms.M[b], terms.Cv[b], terms.g[b])



@njit(cache=True, _nrt=False, inline="always")
def acceleration(plant, tau, ext, internal, fric, qdd, rhs, lu):  # pragma: no cover
    """q̈ [rad/s²] of M q̈ = (τ + τ_ext + τ_int,src) − C q̇ − g − τ_fric, into ``qdd``.

    ``plant``: the true plant's M, C q̇, g (:data:`ModelTerms`, or the loop's terms);
    ``rhs`` (n) and ``lu`` (n, 2n + 1) are scratch.
    """
    Cv, g = plant.Cv, plant.g
    for i in range(tau.shape[0]):
        rhs[i] = (tau[i] + ext[i] + internal[i]) - Cv[i] - g[i] - fric[i]
    solve(plant.M, rhs, qdd, lu)


@njit(cache=True, _nrt=False, inline="always")
def semi_implicit_euler(q, v, qdd, h):  # pragma: no cover - compiled
    """One substep of h [s] in place: v ← v + h q̈, then q ← q + h v (the new v)."""
    for i in range(q.shape[0]):
        v[i] = v[i] + h * qdd[i]
        q[i] = q[i] + h * v[i]


@njit(cache=True, _nrt=False, inline="always")
def internal_truth(internal, applied, tau, fric, qdd, nominal, estimate,
                   out):  # pragma: no cover - compiled
    """The logged τ_int [N·m] of one run into ``out`` (see the module).

    ``nominal`` and ``estimate``: the nominal robot's M, C q̇, g and the estimate's M̂, Ŝq̇, ĝ
    (:data:`ModelTerms`).
    """
    Mn, Cvn, gn, Mh, Sh, gh = (nominal.M, nominal.Cv, nominal.g, estimate.M, estimate.Cv,
                               estimate.g)
    n = tau.shape[0]
    for i in range(n):
        dMq = 0.0
        for j in range(n):
            dMq += (Mn[i, j] - Mh[i, j]) * qdd[j]
        out[i] = (internal[i] + (applied[i] - tau[i])
                  - (fric[i] + dMq + (Cvn[i] - Sh[i]) + (gn[i] - gh[i])))


@njit(cache=True, _nrt=False, inline="always")
def payload_torque(plant, nominal, qdd, out):  # pragma: no cover - compiled
    """The rigid payload's external torque [N·m] of one run into ``out`` (see the module).

    ``plant``, ``nominal``: M, C q̇, g of the plant with its payload and of the payload-free
    robot (:data:`ModelTerms`, or the loop's terms).
    """
    M, Cv, g, Mn, Cvn, gn = plant.M, plant.Cv, plant.g, nominal.M, nominal.Cv, nominal.g
    n = qdd.shape[0]
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += (M[i, j] - Mn[i, j]) * qdd[j]
        out[i] = -(s + (Cv[i] - Cvn[i]) + (g[i] - gn[i]))


@njit(cache=True, _nrt=False, inline="always")
def force_from_torque(J, tau, F, A, w, lu):  # pragma: no cover - compiled
    """Task force F (3,) [N] with Jᵀ F = τ for J (3, n).

    Exact for n = 3, least squares (J Jᵀ F = J τ) for n > 3, the minimum-norm
    F = J (JᵀJ)⁻¹ τ for n < 3. Scratch: A (3, 3), w (3,), lu (3, 7).
    """
    n = J.shape[1]
    if n == 3:
        for i in range(3):
            for j in range(3):
                A[i, j] = J[j, i]
        solve(A, tau, F, lu)
    elif n > 3:
        damped_transpose_solve(J, tau, 0.0, F, A, w, lu)
    else:  # JᵀJ is 1 × 1 or 2 × 2: y = (JᵀJ)⁻¹ τ into w, then F = J y
        a = J[0, 0] ** 2 + J[1, 0] ** 2 + J[2, 0] ** 2
        if n == 1:
            w[0] = tau[0] / a
        else:
            b = J[0, 0] * J[0, 1] + J[1, 0] * J[1, 1] + J[2, 0] * J[2, 1]
            c = J[0, 1] ** 2 + J[1, 1] ** 2 + J[2, 1] ** 2
            det = a * c - b * b
            w[0] = (c * tau[0] - b * tau[1]) / det
            w[1] = (a * tau[1] - b * tau[0]) / det
        for i in range(3):
            s = 0.0
            for j in range(n):
                s += J[i, j] * w[j]
            F[i] = s


@njit(cache=True)
def acceleration_batch(plant, tau, ext, internal, fric):  # pragma: no cover - compiled
    """q̈ (B, n) of every run (:func:`acceleration`; ``plant`` a batch's :data:`ModelTerms`)."""
    B, n = tau.shape
    qdd, rhs, lu = np.empty((B, n)), np.empty(n), np.empty((n, 2 * n + 1))
    for b in range(B):
        acceleration(_run(plant, b), tau[b], ext[b], internal[b], fric[b], qdd[b], rhs, lu)
    return qdd


@njit(cache=True)
def semi_implicit_euler_batch(q, v, qdd, h):  # pragma: no cover - compiled
    """New (q, v), each (B, n), after one substep of every run (inputs unchanged)."""
    q, v = q.copy(), v.copy()
    for b in range(q.shape[0]):
        semi_implicit_euler(q[b], v[b], qdd[b], h)
    return q, v


@njit(cache=True)
def internal_truth_batch(internal, applied, tau, fric, qdd, nominal,
                         estimate):  # pragma: no cover - compiled
    """τ_int (B, n) [N·m] of every run (:func:`internal_truth`)."""
    out = np.empty(tau.shape)
    for b in range(tau.shape[0]):
        internal_truth(internal[b], applied[b], tau[b], fric[b], qdd[b], _run(nominal, b),
                       _run(estimate, b), out[b])
    return out


@njit(cache=True)
def payload_torque_batch(plant, nominal, qdd):  # pragma: no cover - compiled
    """The payload's external torque (B, n) [N·m] of every run (:func:`payload_torque`)."""
    out = np.empty(qdd.shape)
    for b in range(qdd.shape[0]):
        payload_torque(_run(plant, b), _run(nominal, b), qdd[b], out[b])
    return out


@njit(cache=True)
def force_from_torque_batch(J, tau):  # pragma: no cover - compiled
    """Task forces (B, 3) [N] with Jᵀ F = τ for every run (:func:`force_from_torque`)."""
    F, A, w, lu = np.empty((tau.shape[0], 3)), np.empty((3, 3)), np.empty(3), np.empty((3, 7))
    for b in range(tau.shape[0]):
        force_from_torque(J[b], tau[b], F[b], A, w, lu)
    return F
