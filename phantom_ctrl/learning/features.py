"""Extra learned-model inputs computed from [x, ẋ], so a wrapped model works in the loop.

The in-the-loop compensation hands a regressor X = [x, ẋ] (B, 6)
(:func:`phantom_ctrl.controllers.compensation.task_features`). :class:`FeatureRegressor`
wraps any regressor and builds its inputs from that X, so extra inputs need no change in the
simulation. Available features (each 3 columns, task frame):

- ``x``: position [m];
- ``xdot``: velocity [m/s];
- ``tanh_xdot``: tanh(ẋ / v0) [-], a smooth velocity sign that lets a small network represent
  the friction step at ẋ = 0 (Coulomb/Stribeck, Eq. (5)) without spending its tanh units on it.

Joint-space inputs (q, q̇) are not offered: computing them from [x, ẋ] needs inverse kinematics
in the loop. ``[x, xdot]`` (the default) is the paper's input set.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numba import njit
from sklearn.base import BaseEstimator, RegressorMixin, clone

from phantom_ctrl.errors import ConfigError, NotFittedError, ShapeError

__all__ = ["FEATURES", "task_input_features", "FeatureRegressor", "feature_step"]

FEATURES = ("x", "xdot", "tanh_xdot")


@njit(cache=True, _nrt=False)
def feature_step(codes, v0, x, xd, out):  # pragma: no cover - compiled
    """One sample's inputs into ``out``: per code (:data:`FEATURES` index) x, ẋ or tanh(ẋ/v0)."""
    for c in range(codes.shape[0]):
        kind = codes[c]
        for i in range(3):
            out[3 * c + i] = x[i] if kind == 0 else (xd[i] if kind == 1 else
                                                     math.tanh(xd[i] / v0))


@njit(cache=True)
def _features_batch(codes, v0, X):  # pragma: no cover - compiled
    out = np.empty((X.shape[0], 3 * codes.shape[0]))
    for k in range(X.shape[0]):
        feature_step(codes, v0, X[k, :3], X[k, 3:], out[k])
    return out


def task_input_features(
    X: np.ndarray, features: Sequence[str], velocity_scale: float
) -> np.ndarray:
    """Feature matrix (N, 3·len(features)) from X = [x, ẋ] (N, 6) [m, m/s].

    Args:
        X: Task positions and velocities, shape (N, 6).
        features: Names from :data:`FEATURES`, in output order.
        velocity_scale: v0 of ``tanh_xdot`` [m/s], > 0.
    """
    X = np.asarray(X, dtype=float)
    if X.ndim != 2 or X.shape[1] != 6:
        raise ShapeError(f"X must be [x, xdot] with shape (N, 6), got {X.shape}")
    unknown = [f for f in features if f not in FEATURES]
    if unknown or not features:
        raise ConfigError(f"features: unknown or empty {unknown}; available: {FEATURES}")
    codes = np.array([FEATURES.index(f) for f in features], dtype=np.int64)
    return _features_batch(codes, float(velocity_scale), np.ascontiguousarray(X))


class FeatureRegressor(RegressorMixin, BaseEstimator):
    """A regressor on features of [x, ẋ]; ``fit``/``predict`` take X = [x, ẋ] (N, 6).

    Args:
        estimator: The unfitted inner regressor (cloned on fit).
        features: Feature names from :data:`FEATURES`.
        velocity_scale: v0 of ``tanh_xdot`` [m/s].
    """

    def __init__(
        self,
        estimator: Any = None,
        features: Sequence[str] = ("x", "xdot"),
        velocity_scale: float = 0.005,
    ):
        self.estimator = estimator
        self.features = features
        self.velocity_scale = velocity_scale

    def fit(self, X: np.ndarray, y: np.ndarray) -> FeatureRegressor:
        """Fit a clone of the inner estimator on the features of X."""
        if self.estimator is None:
            raise ConfigError("FeatureRegressor needs an inner estimator")
        if not self.velocity_scale > 0:
            raise ConfigError(f"velocity_scale must be > 0 [m/s], got {self.velocity_scale}")
        self.estimator_ = clone(self.estimator)
        self.estimator_.fit(task_input_features(X, self.features, self.velocity_scale), y)
        return self

    def predict(self, X: np.ndarray, return_std: bool = False) -> Any:
        """Predict τ_int (N, n) [N·m] from X = [x, ẋ] (N, 6), with ``return_std`` also its std.

        ``return_std`` is passed to the inner estimator (which must support it).
        """
        if not hasattr(self, "estimator_"):
            raise NotFittedError("FeatureRegressor is not fitted")
        F = task_input_features(X, self.features, self.velocity_scale)
        if return_std:
            return self.estimator_.predict(F, return_std=True)
        return np.asarray(self.estimator_.predict(F), dtype=float)
