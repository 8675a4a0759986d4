"""Learned-model inputs from the task and joint state, so a wrapped model works in the loop.

The in-the-loop compensation hands a regressor X = [x, ẋ] (B, 6), or X = [x, ẋ, q, q̇]
(B, 6 + 2n) to a model that uses a joint feature (:func:`model_inputs`; the simulator, the
estimator and the exports all build X this way, from the state the controller sees).
:class:`FeatureRegressor` wraps any regressor and builds its inputs from that X, so extra
inputs need no change in the simulation. Available features:

- ``x``: end-effector position [m] (3 columns, task frame);
- ``xdot``: end-effector velocity [m/s] (3 columns);
- ``tanh_xdot``: tanh(ẋ / v0) [-] (3 columns), a smooth velocity sign that lets a small
  network represent the friction step at ẋ = 0 (Coulomb/Stribeck, Eq. (5)) without spending
  its tanh units on it;
- ``q``: joint positions [rad] (n columns);
- ``qdot``: joint velocities [rad/s] (n columns);
- ``tanh_qdot``: tanh(q̇ / v0_joint) [-] (n columns), the smooth sign of each joint's velocity,
  where Coulomb friction acts (Eq. (5) is a joint-space law).

For an arm with more than three joints [x, ẋ] does not determine (q, q̇), so joint-dependent
terms (friction, the model error of M, C, g) need the joint features. ``[x, xdot]`` (the
default) is the paper's input set. A model with task features only takes X of width 6 and
also accepts 6 + 2n (the joint columns ignored), so a caller may always pass the full vector.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np

from phantom_ctrl.errors import ConfigError, ShapeError
from phantom_ctrl.jit import njit

__all__ = ["FEATURES", "JOINT_FEATURES", "task_input_features", "is_feature_regressor",
           "feature_step", "feature_codes", "uses_joint_inputs", "model_inputs"]

FEATURES = ("x", "xdot", "tanh_xdot", "q", "qdot", "tanh_qdot")
#: The features of :data:`FEATURES` with one column per joint (codes 3, 4, 5).
JOINT_FEATURES = FEATURES[3:]


@njit(cache=True, _nrt=False)
def feature_step(codes, v0, v0q, x, xd, q, v, out):  # pragma: no cover - compiled
    """One sample's inputs into ``out``, the blocks one after another.

    Per code (:data:`FEATURES` index): x, ẋ or tanh(ẋ / v0) (3 values each), q, q̇ or
    tanh(q̇ / v0q) (n = len(q) values each). v0 [m/s], v0q [rad/s].
    """
    k = 0
    for c in range(codes.shape[0]):
        kind = codes[c]
        if kind < 3:
            for i in range(3):
                out[k + i] = x[i] if kind == 0 else (xd[i] if kind == 1 else
                                                     math.tanh(xd[i] / v0))
            k += 3
        else:
            for i in range(q.shape[0]):
                out[k + i] = q[i] if kind == 3 else (v[i] if kind == 4 else
                                                     math.tanh(v[i] / v0q))
            k += q.shape[0]


@njit(cache=True)
def _features_batch(codes, v0, v0q, X, n, width):  # pragma: no cover - compiled
    out = np.empty((X.shape[0], width))
    for k in range(X.shape[0]):
        feature_step(codes, v0, v0q, X[k, :3], X[k, 3:6], X[k, 6:6 + n], X[k, 6 + n:6 + 2 * n],
                     out[k])
    return out


def feature_codes(features: Sequence[str]) -> np.ndarray:
    """The :data:`FEATURES` indices of ``features`` (int64), as :func:`feature_step` takes them.

    Raises:
        ConfigError: For an unknown name or an empty list.
    """
    unknown = [f for f in features if f not in FEATURES]
    if unknown or not features:
        raise ConfigError(f"features: unknown or empty {unknown}; available: {FEATURES}")
    return np.array([FEATURES.index(f) for f in features], dtype=np.int64)


def _joint_count(X: np.ndarray, joint: bool) -> int:
    """The n of X = [x, ẋ] (N, 6) or [x, ẋ, q, q̇] (N, 6 + 2n); joint features need n ≥ 1."""
    width = X.shape[1] if X.ndim == 2 else -1
    if width >= 6 and (width - 6) % 2 == 0 and (width > 6 or not joint):
        return (width - 6) // 2
    want = "[x, xdot, q, qdot] with shape (N, 6 + 2n)" if joint else \
        "[x, xdot] with shape (N, 6) (or [x, xdot, q, qdot], (N, 6 + 2n))"
    raise ShapeError(f"X must be {want}, got {X.shape}")


def task_input_features(
    X: np.ndarray, features: Sequence[str], velocity_scale: float,
    joint_velocity_scale: float = 0.02,
) -> np.ndarray:
    """Feature matrix (N, 3·task features + n·joint features) from X [m, m/s, rad, rad/s].

    Args:
        X: [x, ẋ] (N, 6), or [x, ẋ, q, q̇] (N, 6 + 2n) (needed by a joint feature; the
            joint columns are ignored by task features).
        features: Names from :data:`FEATURES`, in output order.
        velocity_scale: v0 of ``tanh_xdot`` [m/s], > 0.
        joint_velocity_scale: v0 of ``tanh_qdot`` [rad/s], > 0.

    Raises:
        ShapeError: For an X of the wrong width.
        ConfigError: For an unknown feature.
    """
    X = np.asarray(X, dtype=float)
    codes = feature_codes(features)
    n = _joint_count(X, bool((codes >= 3).any()))
    width = int(sum(3 if c < 3 else n for c in codes))
    return _features_batch(codes, float(velocity_scale), float(joint_velocity_scale),
                           np.ascontiguousarray(X), n, width)


def is_feature_regressor(model: Any, exact: bool = False) -> bool:
    """Whether ``model`` is a FeatureRegressor (``exact``: of that class, not a subclass).

    Without importing it: while its module is not imported, no model is one.
    """
    module = sys.modules.get("phantom_ctrl.learning.feature_regressor")
    if module is None:
        return False
    cls = module.FeatureRegressor
    return type(model) is cls if exact else isinstance(model, cls)


def uses_joint_inputs(model: Any) -> bool:
    """Whether ``model`` takes X = [x, ẋ, q, q̇]: a FeatureRegressor with a joint feature."""
    return is_feature_regressor(model) and any(
        f in JOINT_FEATURES for f in model.features)


def model_inputs(
    model: Any, x: np.ndarray, xdot: np.ndarray, q: np.ndarray, v: np.ndarray
) -> np.ndarray:
    """The X ``model`` takes: [x, ẋ] (N, 6), or [x, ẋ, q, q̇] (N, 6 + 2n) if it uses joints.

    Args:
        model: The learned model (see :func:`uses_joint_inputs`).
        x: End-effector positions (N, 3) [m].
        xdot: End-effector velocities (N, 3) [m/s].
        q: Joint positions (N, n) [rad].
        v: Joint velocities (N, n) [rad/s].
    """
    parts = [x, xdot, q, v] if uses_joint_inputs(model) else [x, xdot]
    return np.concatenate([np.asarray(p, dtype=float) for p in parts], axis=1)


def __getattr__(name: str) -> Any:
    """``FeatureRegressor``, imported on first use (it brings scikit-learn, ≈ 1 s to import)."""
    if name == "FeatureRegressor":
        from phantom_ctrl.learning.feature_regressor import FeatureRegressor

        return FeatureRegressor
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
