"""Sensorless end-effector force estimate: F̂_ext = (Jᵀ)⁺ τ̂_ext in the task frame.

The separated external torque τ̂_ext = τ̂_dist − NN(x, ẋ) (paper Fig. 2) is mapped back to a
task-frame force through the transpose of the position Jacobian, τ_ext = Jᵀ F_ext. With the
SVD J = U Σ Vᵀ the estimate is

    F̂ = U diag(σ_k / (σ_k² + λ²)) Vᵀ τ̂_ext,

the damped least-squares solution of min ‖Jᵀ F − τ̂‖² + λ² ‖F‖². The damping is *variable*
(Nakamura & Hanafusa; Maciejewski & Klein): λ² = λ_max² (1 − (σ_min / ε)²) when the smallest
singular value σ_min is below the threshold ε, and 0 otherwise. Away from singularities the
estimate is the exact (pseudo-)inverse, F̂ = J⁻ᵀ τ̂ for a square J; near one, the gain along
the weakest direction, σ / (σ² + λ²), stays continuous and bounded by
1 / (2 λ_max √(1 − λ_max²/ε²)) instead of growing like 1 / σ_min, and a direction with σ = 0
(a torque that no force can produce) gets no force at all.

Defaults for the PHANToM (J has singular values ≈ 0.17–0.215 m/rad at θ = 0): ε = 0.02 m/rad
(about a tenth of the nominal lever arm) and λ_max = 0.01 m/rad, i.e. at most ≈ 58 N per N·m.

One compiled step, :func:`task_force_step`, is the mapping: the offline :func:`task_force`
calls it for every sample and the online estimator every period. It solves the normal
equations (J Jᵀ + λ² I) F̂ = J τ̂ — the same F̂ as the SVD form above — with σ_min² the
smallest eigenvalue of J Jᵀ (3 × 3, closed form).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from phantom_ctrl.errors import ConfigError, ShapeError
from phantom_ctrl.io.log import RunLog
from phantom_ctrl.jit import njit
from phantom_ctrl.linalg import gram, matvec, smallest_eigenvalue3, solve

__all__ = ["DEFAULT_DAMPING", "DEFAULT_THRESHOLD", "task_force", "task_force_step",
           "attach_force_estimate"]

DEFAULT_DAMPING = 0.01  # λ_max [m/rad]
DEFAULT_THRESHOLD = 0.02  # ε [m/rad]


@njit(cache=True, _nrt=False)
def task_force_step(J, tau, damping, threshold, F, A, w, lu):  # pragma: no cover - compiled
    """F̂ (3,) [N] with (J Jᵀ + λ² I) F̂ = J τ, λ² the variable damping (module docstring).

    J (3, n) [m/rad], τ (n,) [N·m]; ``damping`` λ_max and ``threshold`` ε [m/rad]. Scratch:
    A (3, 3), w (3,), lu (3, 4+).
    """
    gram(J, J, 0.0, A)
    lam2 = 0.0
    if threshold > 0.0:
        s2 = max(smallest_eigenvalue3(A), 0.0)  # σ_min²
        if s2 < threshold * threshold:
            lam2 = damping * damping * (1.0 - s2 / (threshold * threshold))
    for i in range(3):
        A[i, i] += lam2
    matvec(J, tau, w)
    solve(A, w, F, lu)


@njit(cache=True)
def _task_force_batch(J, tau, damping, threshold):  # pragma: no cover - compiled
    B = tau.shape[0]
    F, A, w, lu = np.empty((B, 3)), np.empty((3, 3)), np.empty(3), np.empty((3, 7))
    for b in range(B):
        task_force_step(J[b], tau[b], damping, threshold, F[b], A, w, lu)
    return F


def task_force(
    J: np.ndarray,
    tau: np.ndarray,
    damping: float = DEFAULT_DAMPING,
    threshold: float = DEFAULT_THRESHOLD,
) -> np.ndarray:
    """Task-frame force F̂ (B, 3) [N] with Jᵀ F̂ ≈ τ, batched, damped near singularities.

    Args:
        J: Position Jacobians, shape (3, n) or (B, 3, n) [m/rad].
        tau: Joint torques, shape (n,) or (B, n) [N·m].
        damping: λ_max, the damping reached at an exact singularity [m/rad] (>= 0).
        threshold: ε, the σ_min below which damping starts [m/rad] (>= 0; 0 = never damp).

    Returns:
        F̂ of shape (B, 3) (B = 1 for a single J and τ) [N].

    Raises:
        ShapeError: On inconsistent shapes.
        ConfigError: On negative or non-finite damping or threshold.
    """
    if not (np.isfinite(damping) and np.isfinite(threshold)) or min(damping, threshold) < 0:
        raise ConfigError(f"damping and threshold must be finite and >= 0, got "
                          f"{damping!r}, {threshold!r}")
    Jb = np.asarray(J, dtype=float)
    Jb = Jb[None] if Jb.ndim == 2 else Jb
    tb = np.atleast_2d(np.asarray(tau, dtype=float))
    if Jb.ndim != 3 or tb.ndim != 2 or tb.shape[1] != Jb.shape[2]:
        raise ShapeError(f"J {np.shape(J)} and tau {np.shape(tau)} are inconsistent")
    if tb.shape[0] != Jb.shape[0]:
        if 1 not in (tb.shape[0], Jb.shape[0]):
            raise ShapeError(f"J has {Jb.shape[0]} runs, tau {tb.shape[0]}")
        B = max(tb.shape[0], Jb.shape[0])
        Jb, tb = np.broadcast_to(Jb, (B, *Jb.shape[1:])), np.broadcast_to(tb, (B, tb.shape[1]))
    if Jb.shape[1] != 3:
        raise ShapeError(f"J must have 3 rows (a position Jacobian), got {Jb.shape[1]}")
    return _task_force_batch(np.ascontiguousarray(Jb), np.ascontiguousarray(tb),
                             float(damping), float(threshold))


def attach_force_estimate(
    log: RunLog,
    robot: Any,
    damping: float = DEFAULT_DAMPING,
    threshold: float = DEFAULT_THRESHOLD,
) -> RunLog:
    """Add ``F_ext_hat`` (K, B, 3) [N] = (Jᵀ)⁺ ``tau_ext_hat`` to a log (J from the logged q).

    Args:
        log: A log with ``q`` and ``tau_ext_hat`` (a residual model was attached or in the loop).
        robot: The robot model whose ``jacobian(q)`` (B, 3, n) maps joint to task velocity.
        damping: λ_max [m/rad] of :func:`task_force`.
        threshold: ε [m/rad] of :func:`task_force`.

    Returns:
        A new RunLog with the extra signal (Parquet columns ``F_ext_hat_1..3``).
    """
    if "tau_ext_hat" not in log.signals:
        raise ShapeError("log has no 'tau_ext_hat'; attach a residual model first")
    q, tau = log["q"], log["tau_ext_hat"]
    K, B, n = q.shape
    J = np.asarray(robot.jacobian(q.reshape(K * B, n)), dtype=float).reshape(K * B, -1, n)
    F = task_force(J, tau.reshape(K * B, n), damping, threshold).reshape(K, B, -1)
    signals = {k: np.array(v) for k, v in log.signals.items()}
    signals["F_ext_hat"] = F
    return RunLog(np.array(log.t), signals, dict(log.metadata))
