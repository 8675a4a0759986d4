"""A fitted feed-forward model as plain arrays: what the ONNX and C exporters both write.

:func:`feed_forward` reads a fitted model through its public attributes and returns a
:class:`FeedForwardNet`, the one description both back ends emit (docs/export.md):

    f  = features(in)                          (only inside a FeatureRegressor)
    z0 = (f − c_x) / g_x                       (0 where g_x = 0: a constant training column)
    z_k = tanh(W_k z_{k−1} + b_k)              k = 1 … L hidden layers
    y~ = W_out z_L + b_out [+ W_direct z0]     (the bracket only for the cascade cNN)
    out = g_y ⊙ y~ + c_y                       (de-normalisation to target units)

Exported kinds: the fNN and cNN (:class:`~phantom_ctrl.learning.BayesianMLPRegressor`,
:class:`~phantom_ctrl.learning.CascadeForwardRegressor`), the stock scikit-learn fNN of
:func:`~phantom_ctrl.learning.make_fnn` (``mlp``, any number of tanh hidden layers), and any of
these inside :class:`~phantom_ctrl.learning.feature_regressor.FeatureRegressor` (whose raw input is
[x, ẋ], or [x, ẋ, q, q̇] with a joint feature). NARX (lagged feedback) and other estimators
are refused with a :class:`~phantom_ctrl.errors.ModelError`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from phantom_ctrl.errors import ModelError, NotFittedError

__all__ = ["DenseLayer", "FeedForwardNet", "feed_forward"]

FloatArray = NDArray[np.float64]
_SUPPORTED = ("BayesianMLPRegressor (fNN), CascadeForwardRegressor (cNN), the make_fnn "
              "pipeline (mlp), each optionally inside a FeatureRegressor")


def _frozen(a: Any) -> FloatArray:
    out = np.array(a, dtype=float)
    if not np.all(np.isfinite(out)):
        raise ModelError("the model has non-finite weights or scaling; it cannot be exported")
    out.setflags(write=False)
    return out


@dataclass(frozen=True)
class DenseLayer:
    """One tanh layer ``z = tanh(W z_prev + b)``.

    Attributes:
        W: Weights, shape (n_units, n_prev).
        b: Biases, shape (n_units,).
    """

    W: FloatArray
    b: FloatArray


@dataclass(frozen=True)
class FeedForwardNet:
    """A fitted feed-forward network with its input features and (de-)normalisation.

    Attributes:
        kind: ``"fNN"``, ``"cNN"`` or ``"mlp"``.
        n_in: Number of raw inputs (columns of ``predict``'s X): 6 for [x, ẋ], 6 + 2n for
            [x, ẋ, q, q̇] (a model with joint features).
        features: Feature names built from the raw inputs
            (:mod:`phantom_ctrl.learning.features`), or None when the raw inputs feed the
            network directly.
        velocity_scale: v0 of the ``tanh_xdot`` feature [m/s] (unused without it).
        joint_velocity_scale: v0 of the ``tanh_qdot`` feature [rad/s] (unused without it).
        x_offset, x_gain: Input map, shape (n_features,), in input units.
        hidden: The tanh layers, first to last.
        W_out, b_out: Linear output layer, shape (n_out, n_last), (n_out,).
        W_direct: Direct input-to-output weights (n_out, n_features) of the cNN, or None.
        y_gain, y_offset: Output map, shape (n_out,), in target units.
        clip: Whether the normalised inputs are clipped to [−1, 1] (the training range).
    """

    kind: str
    n_in: int
    features: tuple[str, ...] | None
    velocity_scale: float
    joint_velocity_scale: float
    x_offset: FloatArray
    x_gain: FloatArray
    hidden: tuple[DenseLayer, ...]
    W_out: FloatArray
    b_out: FloatArray
    W_direct: FloatArray | None
    y_gain: FloatArray
    y_offset: FloatArray
    clip: bool = False

    @property
    def n_features(self) -> int:
        """Number of network inputs after the feature expansion."""
        return int(self.x_offset.shape[0])

    @property
    def n_joints(self) -> int:
        """The n of a raw input [x, ẋ, q, q̇] (6 + 2n values); 0 without joint features."""
        return (self.n_in - 6) // 2 if self.uses_joints else 0

    @property
    def uses_joints(self) -> bool:
        """Whether the raw input is [x, ẋ, q, q̇] (a joint feature is used)."""
        from phantom_ctrl.learning.features import JOINT_FEATURES

        return any(f in JOINT_FEATURES for f in self.features or ())

    @property
    def n_out(self) -> int:
        """Number of outputs."""
        return int(self.b_out.shape[0])

    @property
    def sizes(self) -> str:
        """Layer widths from the network inputs to the outputs, e.g. ``"6-12-3"``."""
        widths = [self.n_features, *(layer.b.shape[0] for layer in self.hidden), self.n_out]
        return "-".join(str(n) for n in widths)

    def input_doc(self) -> str:
        """What the raw input vector holds, in which order and unit."""
        if self.uses_joints:
            n = self.n_joints
            return ("[x, ẋ, q, q̇], raw (not normalised): task-frame end-effector position x [m] "
                    f"(3 values), velocity ẋ [m/s] (3 values), then joint positions q [rad] "
                    f"({n} values) and joint velocities q̇ [rad/s] ({n} values)")
        if self.n_in == 6:
            return ("[x, ẋ], raw (not normalised): task-frame end-effector position x [m] "
                    "(3 values), then velocity ẋ [m/s] (3 values)")
        return (f"{self.n_in} raw (not normalised) inputs in the order and units of the "
                "training data (phantom_ctrl's convention: positions x [m], then "
                "velocities ẋ [m/s])")

    def output_doc(self) -> str:
        """What the output vector holds, in which unit."""
        return (f"τ [N·m]: the learned internal disturbance torque τ_int, {self.n_out} "
                "value(s), one per actuated joint (what the model's predict returns)")


def _network(kind: str, x_map: tuple[Any, Any], hidden: list[tuple[Any, Any]],
             out: tuple[Any, Any], W_direct: Any, y_map: tuple[Any, Any],
             clip: bool = False) -> FeedForwardNet:
    """A FeedForwardNet on the raw network inputs (no features) with read-only arrays."""
    x_offset = _frozen(x_map[0])
    return FeedForwardNet(
        kind=kind, n_in=int(x_offset.shape[0]), features=None, velocity_scale=0.0,
        joint_velocity_scale=0.0,
        x_offset=x_offset, x_gain=_frozen(x_map[1]),
        hidden=tuple(DenseLayer(_frozen(W), _frozen(b)) for W, b in hidden),
        W_out=_frozen(out[0]), b_out=_frozen(out[1]),
        W_direct=None if W_direct is None else _frozen(W_direct),
        y_gain=_frozen(y_map[0]), y_offset=_frozen(y_map[1]), clip=bool(clip),
    )


def _bayesian(model: Any) -> FeedForwardNet:
    if not model.is_fitted:
        raise NotFittedError(f"{type(model).__name__} is not fitted; nothing to export")
    net = model.tanh_network()
    return _network("cNN" if net.W_direct is not None else "fNN", (net.x_offset, net.x_gain),
                    [(net.W1, net.b1)], (net.W2, net.b2), net.W_direct,
                    (net.y_gain, net.y_offset), net.clip)


def _mlp_pipeline(model: Any) -> FeedForwardNet:
    """The make_fnn shape: MinMaxScaler → TransformedTargetRegressor(MLPRegressor, MinMaxScaler)."""
    from sklearn.compose import TransformedTargetRegressor
    from sklearn.neural_network import MLPRegressor
    from sklearn.preprocessing import MinMaxScaler

    steps = [step for _, step in model.steps]
    ttr = steps[1] if len(steps) == 2 else None
    if not (isinstance(steps[0], MinMaxScaler) and isinstance(ttr, TransformedTargetRegressor)
            and isinstance(ttr.regressor, MLPRegressor)
            and isinstance(ttr.transformer, MinMaxScaler)):
        names = ", ".join(type(s).__name__ for s in steps)
        raise ModelError(f"cannot export a scikit-learn Pipeline of [{names}]: only the "
                         f"make_fnn pipeline is supported; supported models: {_SUPPORTED}")
    if not hasattr(ttr, "regressor_"):
        raise NotFittedError("the mlp pipeline is not fitted; nothing to export")
    mlp, x_sc, y_sc = ttr.regressor_, steps[0], ttr.transformer_
    if mlp.activation != "tanh" or mlp.out_activation_ != "identity":
        raise ModelError(f"cannot export an MLPRegressor with activation {mlp.activation!r}: "
                         "only tanh hidden layers and a linear output are supported")
    hidden = [(W.T, b) for W, b in zip(mlp.coefs_[:-1], mlp.intercepts_[:-1], strict=True)]
    # MinMaxScaler: z = x·s + m, so x = (z − m) / s: offset −m/s and gain 1/s both ways.
    return _network("mlp", (-x_sc.min_ / x_sc.scale_, 1.0 / x_sc.scale_), hidden,
                    (mlp.coefs_[-1].T, mlp.intercepts_[-1]), None,
                    (1.0 / y_sc.scale_, -y_sc.min_ / y_sc.scale_))


def _core(model: Any) -> FeedForwardNet:
    from sklearn.pipeline import Pipeline

    from phantom_ctrl.learning.bayesian import BayesianMLPRegressor
    from phantom_ctrl.learning.narx import NARXRegressor

    if isinstance(model, BayesianMLPRegressor):
        return _bayesian(model)
    if isinstance(model, Pipeline):
        return _mlp_pipeline(model)
    if isinstance(model, NARXRegressor):
        raise ModelError("cannot export a NARX model (NARXRegressor): it feeds back its own "
                         "lagged outputs, so it is not a static map of [x, ẋ]; supported "
                         f"models: {_SUPPORTED}")
    raise ModelError(f"cannot export a {type(model).__name__}: supported models: {_SUPPORTED}")


def feed_forward(model: Any) -> FeedForwardNet:
    """Read a fitted, exportable model into a :class:`FeedForwardNet`.

    Args:
        model: What ``phantom_ctrl.learning.make_regressor`` builds, fitted.

    Returns:
        The network with read-only arrays.

    Raises:
        ModelError: For a model kind that cannot be exported (NARX, other estimators).
        NotFittedError: For an unfitted model.
    """
    from phantom_ctrl.learning.features import JOINT_FEATURES, FeatureRegressor

    if not isinstance(model, FeatureRegressor):
        return _core(model)
    if not hasattr(model, "estimator_"):
        raise NotFittedError("FeatureRegressor is not fitted; nothing to export")
    if isinstance(model.estimator_, FeatureRegressor):
        raise ModelError("cannot export a FeatureRegressor inside a FeatureRegressor")
    net = _core(model.estimator_)
    features, n = tuple(model.features), int(model.n_joints_)
    width = sum(n if f in JOINT_FEATURES else 3 for f in features)
    if net.n_features != width:
        raise ModelError(f"the inner model takes {net.n_features} inputs but the features "
                         f"{list(features)} give {width}")
    return replace(net, n_in=6 + 2 * n, features=features,
                   velocity_scale=float(model.velocity_scale),
                   joint_velocity_scale=float(model.joint_velocity_scale))
