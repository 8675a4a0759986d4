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
these inside :class:`~phantom_ctrl.learning.features.FeatureRegressor`. NARX (lagged feedback)
and other estimators are refused with a :class:`~phantom_ctrl.errors.ModelError`.
"""

from __future__ import annotations

from dataclasses import dataclass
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
        n_in: Number of raw inputs (columns of ``predict``'s X).
        features: Feature names built from [x, ẋ] (:mod:`phantom_ctrl.learning.features`),
            or None when the raw inputs feed the network directly.
        velocity_scale: v0 of the ``tanh_xdot`` feature [m/s] (unused without it).
        x_offset, x_gain: Input map, shape (n_features,), in input units.
        hidden: The tanh layers, first to last.
        W_out, b_out: Linear output layer, shape (n_out, n_last), (n_out,).
        W_direct: Direct input-to-output weights (n_out, n_features) of the cNN, or None.
        y_gain, y_offset: Output map, shape (n_out,), in target units.
    """

    kind: str
    n_in: int
    features: tuple[str, ...] | None
    velocity_scale: float
    x_offset: FloatArray
    x_gain: FloatArray
    hidden: tuple[DenseLayer, ...]
    W_out: FloatArray
    b_out: FloatArray
    W_direct: FloatArray | None
    y_gain: FloatArray
    y_offset: FloatArray

    @property
    def n_features(self) -> int:
        """Number of network inputs after the feature expansion."""
        return int(self.x_offset.shape[0])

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


def _bayesian(model: Any) -> dict[str, Any]:
    if not model.is_fitted:
        raise NotFittedError(f"{type(model).__name__} is not fitted; nothing to export")
    net = model.tanh_network()
    return dict(
        kind="cNN" if net.W_direct is not None else "fNN", x_offset=net.x_offset,
        x_gain=net.x_gain, hidden=(DenseLayer(_frozen(net.W1), _frozen(net.b1)),),
        W_out=net.W2, b_out=net.b2, W_direct=net.W_direct, y_gain=net.y_gain,
        y_offset=net.y_offset,
    )


def _mlp_pipeline(model: Any) -> dict[str, Any]:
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
    layers = tuple(DenseLayer(_frozen(W.T), _frozen(b))
                   for W, b in zip(mlp.coefs_[:-1], mlp.intercepts_[:-1], strict=True))
    # MinMaxScaler: z = x·s + m, so x = (z − m) / s: offset −m/s and gain 1/s both ways.
    return dict(
        kind="mlp", x_offset=-x_sc.min_ / x_sc.scale_, x_gain=1.0 / x_sc.scale_, hidden=layers,
        W_out=mlp.coefs_[-1].T, b_out=mlp.intercepts_[-1], W_direct=None,
        y_gain=1.0 / y_sc.scale_, y_offset=-y_sc.min_ / y_sc.scale_,
    )


def _core(model: Any) -> dict[str, Any]:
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
    from phantom_ctrl.learning.features import FeatureRegressor

    features: tuple[str, ...] | None = None
    velocity_scale = 0.0
    if isinstance(model, FeatureRegressor):
        if not hasattr(model, "estimator_"):
            raise NotFittedError("FeatureRegressor is not fitted; nothing to export")
        features, velocity_scale = tuple(model.features), float(model.velocity_scale)
        model = model.estimator_
    if isinstance(model, FeatureRegressor):
        raise ModelError("cannot export a FeatureRegressor inside a FeatureRegressor")
    parts = _core(model)
    arrays = {k: (None if v is None else _frozen(v)) for k, v in parts.items()
              if k not in ("kind", "hidden")}
    n_feat = arrays["x_offset"].shape[0]
    n_in = 6 if features is not None else n_feat
    if features is not None and n_feat != 3 * len(features):
        raise ModelError(f"the inner model takes {n_feat} inputs but the features "
                         f"{list(features)} give {3 * len(features)}")
    return FeedForwardNet(kind=parts["kind"], n_in=n_in, features=features,
                          velocity_scale=velocity_scale, hidden=parts["hidden"], **arrays)
