"""Discrete stability of the plant's step under the controller's stiffness and damping.

Linearised at the start posture q0 (q̇ = 0), the task laws act on the joints as
τ = −K_q δq − D_q δq̇ with

    K_q = Jᵀ K_m J + N diag(K_null),   D_q = Jᵀ D_m J + N diag(D_null)

(N the null-space projector at q0, zero without the term). The controller holds τ over the
control period h = ``sim.dt``; the plant integrates it in s = ``sim.substeps`` steps of
semi-implicit Euler on M(q0) q̈ = τ, which over the period gives exactly

    q⁺ = q + h q̇ + c h² M⁻¹ τ,   q̇⁺ = q̇ + h M⁻¹ τ,   c = (s + 1) / (2s)

(c = ½ for RK4, exact for a held torque). The period map Φ of (δq, δq̇) must have no
eigenvalue outside the unit circle. Only c depends on s (1 → ½), so more substeps help only a
loop near the limit; otherwise the gains must come down. The finding's ratio is the gain
margin: the factor α by which K_q and D_q can grow before Φ is unstable.

Not modelled: the observers' compensation loop (checked on its own, :mod:`.observers`), the
gravity and model-error terms, and friction. A controller without ``linear_gains`` (the
contract of :mod:`phantom_ctrl.controllers.base`) is not checked.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from phantom_ctrl.sim.checks.report import Finding

__all__ = ["joint_gains", "period_map", "spectral_radius", "gain_margin", "plant_step"]

#: |z| above 1 by more than this counts as unstable (a free direction has a double pole at 1).
_TOL = 1e-6
_MAX_SUBSTEPS = 1000  # sim.substeps' upper bound
_MAX_MARGIN = 1e6


def joint_gains(controller: Any, J: np.ndarray, M_hat: np.ndarray) -> tuple[Any, Any] | None:
    """(K_q, D_q) (n, n) of the law at one posture: its ``linear_gains``, or None without one.

    Args:
        controller: The controller (the contract: :mod:`phantom_ctrl.controllers.base`).
        J: Position Jacobian at q0 (3, n) [m/rad].
        M_hat: The estimate's M̂(q0) (n, n) [kg·m²] (the null-space projector's).
    """
    gains = getattr(controller, "linear_gains", None)
    return None if gains is None else gains(J, M_hat)


def period_map(M: np.ndarray, Kq: np.ndarray, Dq: np.ndarray, dt: float, c: float) -> np.ndarray:
    """Φ (2n, 2n) of (δq, δq̇) over one control period (module docstring)."""
    n = M.shape[0]
    A = np.linalg.solve(M, np.hstack([Kq, Dq]))  # M⁻¹ [K_q D_q]
    eye = np.eye(n)
    top = np.hstack([eye, dt * eye]) - c * dt * dt * A
    bottom = np.hstack([np.zeros((n, n)), eye]) - dt * A
    return np.vstack([top, bottom])


def spectral_radius(Phi: np.ndarray) -> float:
    """The largest |z| over the eigenvalues z of Φ."""
    return float(np.max(np.abs(np.linalg.eigvals(Phi))))


def _stable(M: np.ndarray, Kq: np.ndarray, Dq: np.ndarray, dt: float, c: float) -> bool:
    return spectral_radius(period_map(M, Kq, Dq, dt, c)) <= 1.0 + _TOL


def gain_margin(M: np.ndarray, Kq: np.ndarray, Dq: np.ndarray, dt: float, c: float) -> float:
    """The largest α (up to 1e6) with α·(K_q, D_q) stable, by bisection in log α."""
    lo, hi = 0.0, 1.0
    if _stable(M, Kq, Dq, dt, c):
        lo, hi = 1.0, 2.0
        while hi < _MAX_MARGIN and _stable(M, hi * Kq, hi * Dq, dt, c):
            lo, hi = hi, 2.0 * hi
        if hi >= _MAX_MARGIN:
            return float("inf")
    elif not _stable(M, 1e-9 * Kq, 1e-9 * Dq, dt, c):
        return 0.0
    else:
        lo = 1e-9
    for _ in range(12 if lo >= 1.0 else 40):  # a factor-2 bracket to 0.02 % in 12 halvings
        mid = np.sqrt(lo * hi)
        lo, hi = (mid, hi) if _stable(M, mid * Kq, mid * Dq, dt, c) else (lo, mid)
    return float(lo)


def _c(settings: Any, substeps: int) -> float:
    return 0.5 if settings.integrator == "rk4" else (substeps + 1) / (2.0 * substeps)


def _substeps_needed(M: Any, Kq: Any, Dq: Any, settings: Any) -> int | None:
    """The fewest substeps (up to 1000) that make the step stable, or None."""
    if settings.integrator == "rk4":
        return None
    tried = [s for s in range(settings.substeps + 1, 65)]
    tried += sorted({int(round(64 * 1.25**k)) for k in range(1, 32)} - set(tried))
    for s in (s for s in tried if s <= _MAX_SUBSTEPS):
        if _stable(M, Kq, Dq, settings.dt, _c(settings, s)):
            return s
    return None


def plant_step(sim: Any, M: np.ndarray, J: np.ndarray, M_hat: np.ndarray) -> Finding | None:
    """The plant step's stability at the start posture of one run (module docstring).

    Args:
        sim: The built simulation (controller, settings).
        M: The plant's M(q0) (n, n) [kg·m²].
        J: Position Jacobian at q0 (3, n) [m/rad].
        M_hat: The estimate's M̂(q0) (n, n) [kg·m²].

    Returns:
        The finding (an error if unstable), or None for a controller it does not model.
    """
    gains = joint_gains(sim.controller, J, M_hat)
    if gains is None:
        return None
    Kq, Dq = gains
    s = sim.settings
    c = _c(s, s.substeps)
    margin = gain_margin(M, Kq, Dq, s.dt, c)
    w = float(np.sqrt(max(np.max(np.real(np.linalg.eigvals(np.linalg.solve(M, Kq)))), 0.0)))
    d = float(np.max(np.abs(np.linalg.eigvals(np.linalg.solve(M, Dq)))))
    mode = (f"the fastest closed-loop mode ω = {w:.4g} rad/s (ω·dt = {w * s.dt:.3g}; damping "
            f"rate {d:.4g} 1/s, ·dt = {d * s.dt:.3g})")
    if margin >= 1.0:
        return Finding("plant step", "ok", margin, (
            f"{mode}: the plant's step at sim.dt = {s.dt:g} s is stable up to ×{margin:.3g} "
            f"the controller's gains"))
    needed = _substeps_needed(M, Kq, Dq, s)
    fix = (f"needs sim.substeps ≥ {needed} or lower gains" if needed is not None else
           f"lower the controller's stiffness and damping to under {margin:.3g} times these "
           f"(or shorten sim.dt)")
    return Finding("plant step", "error", margin, (
        f"controller: the plant's step is unstable at sim.dt = {s.dt:g} s with "
        f"sim.substeps = {s.substeps}: {mode}, from M(q0)⁻¹ and the controller's joint-space "
        f"stiffness and damping, grows each period; {fix}"))
