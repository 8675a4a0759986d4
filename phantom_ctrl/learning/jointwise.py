"""A joint-wise network: one small Bayesian network per joint on that joint's own inputs.

What an identified model leaves of a real arm's internal torque is mostly per joint: the
friction's shape (Stribeck, the smoothing of the sign, asymmetry), which depends on the joint's
own velocity (and position). A network that maps every joint's inputs to every joint's torque
must also learn that the other joints do not matter; with 7 joints it cannot, from one log,
and it extrapolates wildly on a combination of joint velocities it has not seen. Joint i's
network here sees only joint i's features (``q_i``, ``qdot_i``, ``tanh(qdot_i / v0)``) and
predicts τ_int,i, so it generalises to any combination of the joints' motions it has seen one
by one.

The n sub-networks (each trained by trainbr,
:class:`~phantom_ctrl.learning.bayesian.BayesianMLPRegressor`) are assembled into **one**
block-structured network (zero weights between the blocks), a plain fitted
``BayesianMLPRegressor`` inside a
:class:`~phantom_ctrl.learning.feature_regressor.FeatureRegressor`: the compiled loop, the
online estimator, the predictive std and the domain check, the array store and the ONNX/C
export take it unchanged. Its weight posterior is the sub-networks' posteriors side by side
(the structural zeros have none).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from phantom_ctrl.errors import ConfigError, ShapeError
from phantom_ctrl.learning.bayesian import BayesianMLPRegressor
from phantom_ctrl.learning.features import JOINT_FEATURES, FeatureRegressor, task_input_features
from phantom_ctrl.learning.mapminmax import MapMinMax
from phantom_ctrl.learning.network import NetLayout

__all__ = ["fit_jointwise"]

_STRUCTURAL = 1e12  # Hessian diagonal of a structural zero (its posterior variance ≈ 0)


def _ro(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


def fit_jointwise(
    inner: BayesianMLPRegressor,
    features: Sequence[str],
    X: np.ndarray,
    y: np.ndarray,
    joint_velocity_scale: float = 0.02,
) -> FeatureRegressor:
    """Fit one network per joint on its own features and assemble them into one.

    Args:
        inner: The unfitted sub-network (its settings: hidden units per joint, epochs, seed).
        features: Joint features only (:data:`~phantom_ctrl.learning.features.JOINT_FEATURES`).
        X: [x, ẋ, q, q̇] (N, 6 + 2n) [m, m/s, rad, rad/s].
        y: Targets τ_int (N, n) [N·m].
        joint_velocity_scale: v0 of ``tanh_qdot`` [rad/s].

    Returns:
        A fitted FeatureRegressor(features) whose network is the block-structured assembly.

    Raises:
        ConfigError: On a task-space feature or no feature.
        ShapeError: On inconsistent shapes.
    """
    features = tuple(features)
    if not features or any(f not in JOINT_FEATURES for f in features):
        raise ConfigError(f"structure 'joint' takes joint features only {JOINT_FEATURES}, "
                          f"got {list(features)}")
    X, y = np.asarray(X, dtype=float), np.asarray(y, dtype=float)
    if y.ndim != 2 or X.ndim != 2 or X.shape[0] != y.shape[0]:
        raise ShapeError(f"X (N, 6 + 2n) and y (N, n) expected, got {X.shape}, {y.shape}")
    n = y.shape[1]
    if X.shape[1] != 6 + 2 * n:
        raise ShapeError(f"X must be [x, xdot, q, qdot] with {6 + 2 * n} columns, got {X.shape}")
    F = task_input_features(X, features, 1.0, joint_velocity_scale)  # blocks of n columns
    k = len(features)
    subs = []
    for i in range(n):
        cols = [b * n + i for b in range(k)]
        rs = inner.random_state
        seed = rs + i if isinstance(rs, int) else rs
        sub = BayesianMLPRegressor(**{**inner.get_params(), "random_state": seed})
        subs.append((cols, sub.fit(F[:, cols], y[:, i:i + 1])))
    model = FeatureRegressor(inner, features, joint_velocity_scale=joint_velocity_scale)
    model.estimator_ = _assemble(inner, subs, F.shape[1], n, F, y)
    model.n_joints_ = n
    return model


def _assemble(inner: BayesianMLPRegressor, subs: list, n_in: int, n: int, F: np.ndarray,
              y: np.ndarray) -> BayesianMLPRegressor:
    """One BayesianMLPRegressor whose blocks are the sub-networks (posterior side by side)."""
    if any(s.direct_connection for _, s in subs):
        raise ConfigError("structure 'joint' does not combine with direct_connection")
    H = [s._layout.n_hidden for _, s in subs]
    layout = NetLayout(n_in, int(sum(H)), n, False)
    w = np.zeros(layout.n_params)
    w1b, w2b = layout.unpack(w)  # views into w
    p = layout.n_params
    cov, hess = np.zeros((p, p)), np.diag(np.full(p, _STRUCTURAL))
    x_off, x_gain = np.zeros(n_in), np.ones(n_in)
    y_off, y_gain = np.zeros(n), np.ones(n)
    noise, threshold = np.zeros(n), np.zeros(n)
    h0 = 0
    for i, ((cols, sub), h) in enumerate(zip(subs, H, strict=True)):
        s1, s2 = sub._layout.unpack(sub._w)
        w1b[h0:h0 + h][:, cols] = s1[:, :-1]
        w1b[h0:h0 + h, -1] = s1[:, -1]
        w2b[i, h0:h0 + h] = s2[0, :h]
        w2b[i, layout.n_hidden] = s2[0, h]
        x_off[cols], x_gain[cols] = sub.x_map_.offset, sub.x_map_.gain
        y_off[i], y_gain[i] = sub.y_map_.offset[0], sub.y_map_.gain[0]
        # where each of the sub-network's packed parameters sits in the assembly
        rows = np.arange(h0, h0 + h)
        idx1 = (rows[:, None] * (n_in + 1) + np.array(cols + [n_in])[None, :]).ravel()
        idx2 = layout.n_hidden_params + i * layout.n_out_cols + np.concatenate(
            [np.arange(h0, h0 + h), [layout.n_hidden]])
        idx = np.concatenate([idx1, idx2])
        if sub.posterior_cov_ is not None:
            cov[np.ix_(idx, idx)] = sub.posterior_cov_
            L = np.asarray(sub.hessian_cholesky_)
            hess[np.ix_(idx, idx)] = L @ L.T
            noise[i] = float(sub.output_noise_var_[0])
            threshold[i] = float(sub.std_threshold_[0])
        h0 += h
    out = BayesianMLPRegressor(**{**inner.get_params(), "hidden_layer_sizes": layout.n_hidden})
    out._layout, out._w = layout, _ro(w)
    out._y_1d = False
    out.x_map_ = MapMinMax._frozen(x_off, x_gain)
    out.y_map_ = MapMinMax._frozen(y_off, y_gain)
    W1b, W2b = layout.unpack(out._w)
    out.coefs_ = [_ro(W1b[:, :-1].T), _ro(W2b[:, :layout.n_hidden].T)]
    out.intercepts_ = [_ro(W1b[:, -1]), _ro(W2b[:, layout.n_hidden])]
    out.direct_coef_ = None
    first = subs[0][1]
    out.gamma_ = float(sum(s.gamma_ for _, s in subs))
    out.alpha_, out.beta_ = first.alpha_, first.beta_  # (per joint in the sub-networks)
    out.noise_std_ = float(np.sqrt(np.mean(noise))) if noise.any() else first.noise_std_
    out.n_params_, out.n_epochs_ = layout.n_params, int(first.n_epochs_)  # (its loss curve)
    out.loss_curve_ = _ro(first.loss_curve_)
    out.stop_reason_ = "; ".join(sorted({str(s.stop_reason_) for _, s in subs}))
    out.n_features_in_, out.n_outputs_ = n_in, n
    out.validation_score_ = out.validation_rmse_ = None  # type: ignore[assignment]
    out.n_train_rows_ = int(first.n_train_rows_)
    regularised = all(s.posterior_cov_ is not None for _, s in subs)
    if regularised:
        out.posterior_cov_ = _ro(cov)
        out.hessian_cholesky_ = _ro(np.linalg.cholesky(0.5 * (hess + hess.T)))
        out.output_noise_var_ = _ro(noise)
        out.std_threshold_ = _ro(threshold)
    else:
        out.posterior_cov_ = out.hessian_cholesky_ = None
        out.output_noise_var_ = out.std_threshold_ = None
    return out
