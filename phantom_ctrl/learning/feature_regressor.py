"""The regressor on task and joint features (:mod:`phantom_ctrl.learning.features`).

Its own module because it is a scikit-learn estimator: the simulator and the online
estimator import the features without scikit-learn (≈ 1 s at start-up); it stays reachable
as ``phantom_ctrl.learning.features.FeatureRegressor`` (models saved with that name load).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin, clone

from phantom_ctrl.errors import ConfigError, NotFittedError, ShapeError
from phantom_ctrl.learning.features import _joint_count, task_input_features, uses_joint_inputs

__all__ = ["FeatureRegressor"]


class FeatureRegressor(RegressorMixin, BaseEstimator):
    """A regressor on features of the task and joint state; ``fit``/``predict`` take X.

    X is [x, ẋ] (N, 6), or [x, ẋ, q, q̇] (N, 6 + 2n) with a joint feature (then n, the
    number of joints, is read from X at fit: ``n_joints_``, 0 without joint features).

    Args:
        estimator: The unfitted inner regressor (cloned on fit).
        features: Feature names from :data:`FEATURES`.
        velocity_scale: v0 of ``tanh_xdot`` [m/s].
        joint_velocity_scale: v0 of ``tanh_qdot`` [rad/s].
    """

    def __init__(
        self,
        estimator: Any = None,
        features: Sequence[str] = ("x", "xdot"),
        velocity_scale: float = 0.005,
        joint_velocity_scale: float = 0.02,
    ):
        self.estimator = estimator
        self.features = features
        self.velocity_scale = velocity_scale
        self.joint_velocity_scale = joint_velocity_scale

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Unpickle; a model saved before joint features gets their defaults."""
        state.setdefault("joint_velocity_scale", 0.02)
        if "estimator_" in state:
            state.setdefault("n_joints_", 0)
        super().__setstate__(state)

    def fit(self, X: np.ndarray, y: np.ndarray) -> FeatureRegressor:
        """Fit a clone of the inner estimator on the features of X."""
        if self.estimator is None:
            raise ConfigError("FeatureRegressor needs an inner estimator")
        for name, unit in (("velocity_scale", "m/s"), ("joint_velocity_scale", "rad/s")):
            if not getattr(self, name) > 0:
                raise ConfigError(f"{name} must be > 0 [{unit}], got {getattr(self, name)}")
        X = np.asarray(X, dtype=float)
        F = self._features(X)
        self.n_joints_ = _joint_count(X, True) if uses_joint_inputs(self) else 0
        self.estimator_ = clone(self.estimator)
        self.estimator_.fit(F, y)
        return self

    def _features(self, X: np.ndarray) -> np.ndarray:
        return task_input_features(X, self.features, self.velocity_scale,
                                   self.joint_velocity_scale)

    def predict(self, X: np.ndarray, return_std: bool = False) -> Any:
        """Predict τ_int (N, n) [N·m] from X (see the class), with ``return_std`` also its std.

        ``return_std`` is passed to the inner estimator (which must support it).

        Raises:
            ShapeError: For an X whose joint columns are not those of the fitted n joints.
        """
        if not hasattr(self, "estimator_"):
            raise NotFittedError("FeatureRegressor is not fitted")
        X = np.asarray(X, dtype=float)
        if self.n_joints_ and X.ndim == 2 and X.shape[1] != 6 + 2 * self.n_joints_:
            raise ShapeError(f"X must be [x, xdot, q, qdot] of {self.n_joints_} joints, "
                             f"shape (N, {6 + 2 * self.n_joints_}), got {X.shape}")
        F = self._features(X)
        if return_std:
            return self.estimator_.predict(F, return_std=True)
        return np.asarray(self.estimator_.predict(F), dtype=float)
