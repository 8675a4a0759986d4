"""Optional Stribeck fit of the friction residual (Eq. (5) of the paper), per joint.

Given the torque left once the identified rigid-body part is removed, fit
τ_f = Fc·sign(θ̇) + (Fs − Fc)·sign(θ̇)·exp(−|θ̇/vs|^σ) + Fv·θ̇ with ``scipy.optimize.least_squares``
(bounded: Fc, Fs, Fv ≥ 0, vs > 0; σ fixed).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from phantom_ctrl.errors import ShapeError
from phantom_ctrl.model.friction import StribeckFriction

__all__ = ["StribeckFit", "fit_stribeck"]


@dataclass(frozen=True)
class StribeckFit:
    """Fitted Stribeck friction and its per-joint RMS residual [N·m].

    Attributes:
        friction: The fitted model.
        rms: RMS of the fit residual per joint [N·m].
    """

    friction: StribeckFriction
    rms: np.ndarray


def _fit_joint(
    v: np.ndarray, tau: np.ndarray, sigma: float, vs0: float
) -> tuple[np.ndarray, float]:
    s = np.sign(v)

    def residual(x: np.ndarray) -> np.ndarray:
        Fc, Fs, Fv, vs = x
        return s * (Fc + (Fs - Fc) * np.exp(-(np.abs(v / vs) ** sigma))) + Fv * v - tau

    A = np.column_stack([s, v])
    Fc0, Fv0 = np.clip(np.linalg.lstsq(A, tau, rcond=None)[0], 1e-9, None)
    res = least_squares(
        residual, [Fc0, Fc0, Fv0, vs0], bounds=([0, 0, 0, 1e-6], [np.inf, np.inf, np.inf, np.inf])
    )
    return res.x, float(np.sqrt(np.mean(res.fun**2)))


def fit_stribeck(
    v: np.ndarray, tau_friction: np.ndarray, sigma: float = 2.0, vs0: float = 0.01
) -> StribeckFit:
    """Fit Stribeck friction to a friction-torque residual.

    Args:
        v: Joint velocities, shape (K, n) [rad/s].
        tau_friction: Friction torque samples (measured τ minus the rigid-body model), (K, n)
            [N·m].
        sigma: Stribeck exponent σ (fixed).
        vs0: Initial Stribeck velocity [rad/s].

    Raises:
        ShapeError: On mismatched shapes.
    """
    v, tau = np.atleast_2d(v), np.atleast_2d(tau_friction)
    if v.shape != tau.shape:
        raise ShapeError(f"v and tau_friction must share a shape, got {v.shape}, {tau.shape}")
    fits = [_fit_joint(v[:, i], tau[:, i], sigma, vs0) for i in range(v.shape[1])]
    x = np.array([f[0] for f in fits])
    friction = StribeckFriction(Fc=x[:, 0], Fs=x[:, 1], Fv=x[:, 2], vs=x[:, 3], sigma=sigma)
    return StribeckFit(friction, np.array([f[1] for f in fits]))
