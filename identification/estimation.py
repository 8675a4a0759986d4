"""Ordinary and weighted least squares of the base parameters (docs/algorithms.md §7).

OLS: β̂ = argmin ‖W_b β − τ‖² over the stacked samples. WLS (Gautier): from the OLS residual,
σ̂_i² = ‖τ_i − W_{b,i} β̂‖² / (K_i − b) per joint i; the rows of joint i are divided by σ̂_i and
the problem is solved again. Standard errors come from σ̂² (W̄ᵀW̄)⁻¹ of the weighted problem.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from identification.base import BaseParameters
from identification.data import JointData, lowpass
from identification.regressor import Regressor
from phantom_ctrl.errors import ConfigError, ShapeError
from phantom_ctrl.model.terms import readonly

__all__ = [
    "Estimate",
    "Conditioning",
    "least_squares",
    "identify",
    "condition_number",
    "prepare",
    "row_weights",
]


@dataclass(frozen=True)
class Estimate:
    """Result of a least-squares fit of the base parameters.

    Attributes:
        beta: Identified base parameters β̂, shape (b,) (units of :attr:`BaseParameters.units`).
        std_error: Standard errors of β̂, shape (b,).
        sigma: Per-joint residual standard deviation σ̂_i, shape (n,) [N·m].
        method: ``"ols"`` or ``"wls"``.
        n_samples: Number of samples K used.
        condition_number: Condition number of the column-normalised base regressor.
    """

    beta: np.ndarray
    std_error: np.ndarray
    sigma: np.ndarray
    method: str
    n_samples: int
    condition_number: float


def condition_number(W_b: np.ndarray) -> float:
    """Condition number of a stacked base regressor with columns scaled to unit 2-norm.

    Column normalisation makes the number independent of the parameter units
    (docs/algorithms.md §7); a zero column gives ``inf``.
    """
    W = W_b.reshape(-1, W_b.shape[-1])
    norms = np.linalg.norm(W, axis=0)
    if np.any(norms == 0):
        return float("inf")
    s = np.linalg.svd(W / norms, compute_uv=False)
    return float(s[0] / s[-1]) if s[-1] > 0 else float("inf")


def _solve(W: np.ndarray, y: np.ndarray) -> np.ndarray:
    return np.linalg.lstsq(W, y, rcond=None)[0]


def _sigma(W_b: np.ndarray, tau: np.ndarray, beta: np.ndarray) -> np.ndarray:
    K, _, b = W_b.shape
    res = tau - W_b @ beta
    return np.sqrt(np.sum(res**2, axis=0) / max(K - b, 1))


def least_squares(
    W_b: np.ndarray, tau: np.ndarray, method: Literal["ols", "wls"] = "wls"
) -> Estimate:
    """Fit β̂ to τ_k = W_{b,k} β.

    Args:
        W_b: Base regressor per sample, shape (K, n, b).
        tau: Torques, shape (K, n) [N·m].
        method: ``"ols"`` or ``"wls"`` (Gautier's per-joint weighting).

    Raises:
        ShapeError: On inconsistent shapes.
        ConfigError: On an unknown method or fewer rows than parameters.
    """
    if W_b.ndim != 3 or tau.shape != W_b.shape[:2]:
        raise ShapeError(f"W_b (K, n, b) and tau (K, n) mismatch: {W_b.shape}, {tau.shape}")
    if method not in ("ols", "wls"):
        raise ConfigError(f"estimation method must be 'ols' or 'wls', got {method!r}")
    K, n, b = W_b.shape
    if K * n < b:
        raise ConfigError(f"{K * n} rows for {b} base parameters")
    weights = row_weights(W_b, tau, method) if method == "wls" else np.ones(n)
    Ww = (W_b * weights[None, :, None]).reshape(-1, b)
    beta = _solve(Ww, (tau * weights).reshape(-1))
    sigma = _sigma(W_b, tau, beta)
    res_w = ((tau - W_b @ beta) * weights).reshape(-1)
    s2 = float(res_w @ res_w) / max(K * n - b, 1)
    cov = s2 * np.linalg.pinv(Ww.T @ Ww)
    return Estimate(
        beta=readonly(beta),
        std_error=readonly(np.sqrt(np.clip(np.diag(cov), 0.0, None))),
        sigma=readonly(sigma),
        method=method,
        n_samples=K,
        condition_number=condition_number(W_b),
    )


def row_weights(W_b: np.ndarray, tau: np.ndarray, method: Literal["ols", "wls"]) -> np.ndarray:
    """Per-joint row weights 1/σ̂_i [1/(N·m)] from the OLS residual (Gautier's WLS).

    ``"wls"``: σ̂_i per joint; ``"ols"``: one pooled σ̂ for every joint (the same minimiser as
    unweighted OLS, but the weighted residual is then in units of the noise).

    Args:
        W_b: Base regressor per sample, shape (K, n, b).
        tau: Torques, shape (K, n) [N·m].
        method: ``"ols"`` or ``"wls"``.
    """
    K, n, b = W_b.shape
    sigma = _sigma(W_b, tau, _solve(W_b.reshape(-1, b), tau.reshape(-1)))
    if method == "ols":
        sigma = np.full(n, np.sqrt(np.mean(sigma**2)))
    scale = np.sqrt(np.mean(tau**2, axis=0)) + np.finfo(float).tiny
    return 1.0 / np.maximum(sigma, 1e-9 * scale)


@dataclass(frozen=True)
class Conditioning:
    """Parallel filtering and sample selection applied before the fit.

    Attributes:
        cutoff: Butterworth cutoff applied to τ and to every regressor column [Hz], or None.
        order: Filter order (zero phase).
        trim: Time dropped at each end (filter edge effects) [s].
        decimate: Keep every ``decimate``-th sample after filtering.
        velocity_threshold: Drop samples with any |θ̇_i| below this [rad/s] (so that sign(θ̇)
            is well defined).
    """

    cutoff: float | None = None
    order: int = 4
    trim: float = 0.0
    decimate: int = 1
    velocity_threshold: float = 0.0


def identify(
    regressor: Regressor,
    base: BaseParameters,
    data: JointData,
    method: Literal["ols", "wls"] = "wls",
    conditioning: Conditioning | None = None,
) -> Estimate:
    """Estimate the base parameters from complete joint data.

    Args:
        regressor: The regressor (its known armature torque is subtracted from τ).
        base: The base-parameter definition.
        data: Complete data (see :func:`identification.data.condition`).
        method: ``"ols"`` or ``"wls"``.
        conditioning: Parallel filtering, trimming, decimation; default none.

    Raises:
        ConfigError: If the data is incomplete or too few samples remain.
    """
    W_b, tau = prepare(regressor, base, data, conditioning)
    return least_squares(W_b, tau, method)


def prepare(
    regressor: Regressor,
    base: BaseParameters,
    data: JointData,
    conditioning: Conditioning | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The base regressor and torques :func:`identify` fits, after conditioning.

    The known armature torque is subtracted from τ; τ and every regressor column are filtered
    with the same zero-phase low-pass; the edges are trimmed, slow samples dropped, the rest
    decimated.

    Args:
        regressor: The regressor.
        base: The base-parameter definition.
        data: Complete data (see :func:`identification.data.condition`).
        conditioning: Parallel filtering, trimming, decimation; default none.

    Returns:
        ``(W_b, tau)`` of shapes (K, n, b) and (K, n) [N·m].

    Raises:
        ConfigError: If the data is incomplete or too few samples remain.
    """
    if not data.complete:
        raise ConfigError("identify needs complete data (q, v, a, tau); call condition() first")
    c = Conditioning() if conditioning is None else conditioning
    q, v, a = data.q, data.v, data.a
    assert v is not None and a is not None  # data.complete
    W_b = base.project(regressor.matrix(q, v, a))
    tau = data.tau - regressor.known_torque(q, v, a)
    W_b, tau = lowpass(W_b, data.dt, c.cutoff, c.order), lowpass(tau, data.dt, c.cutoff, c.order)
    t = data.t
    keep = (t >= t[0] + c.trim) & (t <= t[-1] - c.trim)
    keep &= np.all(np.abs(v) >= c.velocity_threshold, axis=1)
    idx = np.flatnonzero(keep)[:: max(1, int(c.decimate))]
    if idx.size * regressor.nv < base.count:
        raise ConfigError(f"only {idx.size} samples left after trimming and velocity threshold")
    return W_b[idx], tau[idx]
