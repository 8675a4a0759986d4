"""NARX network: MATLAB ``narxnet(1:2, 1:2, 12)``, trained open loop (docs/algorithms.md §5).

    y(t) = W2 tanh(W_u [u(t-1); u(t-2)] + W_y [y(t-1); y(t-2)] + b1) + b2

Training is open loop (series-parallel, teacher-forced): the ``y`` slots hold the measured
outputs, so it is a static regression on lagged features and trainbr applies unchanged.
Deployment is closed loop (parallel): the network feeds back its own predictions. The paper
(§II-D, §III-C) reports NARX far worse than the fNN because its training data concatenated
separate trajectories; ``respect_boundaries=False`` reproduces that naive concatenation.
At 100 Hz ``y(t-1)`` is close to ``y(t)``, so open-loop scores look near perfect; judge NARX
in closed loop and expect drift.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.base import BaseEstimator

from phantom_ctrl.errors import ConfigError, NotFittedError, ShapeError
from phantom_ctrl.learning.bayesian import BayesianMLPRegressor
from phantom_ctrl.learning.lags import as_sequences, lagged_features, stack_lagged

__all__ = ["NARXRegressor"]

FloatArray = NDArray[np.float64]


def _delays(delays: Sequence[int], name: str, minimum: int) -> tuple[int, ...]:
    out = tuple(int(k) for k in delays)
    if not out or min(out) < minimum or len(set(out)) != len(out):
        raise ConfigError(f"{name} must be distinct ints >= {minimum}, got {delays!r}")
    return out


class NARXRegressor(BaseEstimator):
    """NARX model: a :class:`BayesianMLPRegressor` on tapped delay lines of ``u`` and ``y``.

    Args:
        input_delays: Delays of the exogenous input ``u`` [samples]; no delay 0 by default.
        feedback_delays: Delays of the fed-back output ``y`` [samples], all >= 1.
        hidden: Number of tanh hidden units.
        max_epochs: trainbr epoch limit.
        mu: Initial LM damping.
        mu_dec: Damping factor after an accepted step.
        mu_inc: Damping factor after a rejected step.
        mu_max: trainbr stops when the damping reaches this value.
        min_grad: trainbr stops when the gradient norm falls below this value.
        regularization: False trains with plain LM.
        respect_boundaries: True builds lags within each sequence only; False concatenates the
            sequences first (the paper's naive setup).
        n_jobs: Threads for the trainer (see :class:`BayesianMLPRegressor`).
        random_state: Seed for the initialisation.
        verbose: Print training progress.

    Attributes:
        estimator_: The fitted :class:`BayesianMLPRegressor` on the lagged features.
        max_delay_: Largest delay ``d`` [samples]; the initial condition has ``d`` samples.
        n_inputs_: Number of exogenous input channels.
        n_outputs_: Number of output channels.
    """

    def __init__(
        self, input_delays: Sequence[int] = (1, 2), feedback_delays: Sequence[int] = (1, 2),
        hidden: int = 12, max_epochs: int = 1000, mu: float = 0.005, mu_dec: float = 0.1,
        mu_inc: float = 10.0, mu_max: float = 1e10, min_grad: float = 1e-7,
        regularization: bool = True, respect_boundaries: bool = True,
        n_jobs: int | None = None, random_state: int | np.random.Generator | None = None,
        verbose: bool = False,
    ):
        self.input_delays = input_delays
        self.feedback_delays = feedback_delays
        self.hidden = hidden
        self.max_epochs = max_epochs
        self.mu = mu
        self.mu_dec = mu_dec
        self.mu_inc = mu_inc
        self.mu_max = mu_max
        self.min_grad = min_grad
        self.regularization = regularization
        self.respect_boundaries = respect_boundaries
        self.n_jobs = n_jobs
        self.random_state = random_state
        self.verbose = verbose
        self._checked_delays()

    def _checked_delays(self) -> tuple[tuple[int, ...], tuple[int, ...]]:
        return (_delays(self.input_delays, "input_delays", 0),
                _delays(self.feedback_delays, "feedback_delays", 1))

    def fit(
        self, U: ArrayLike | Sequence[ArrayLike], Y: ArrayLike | Sequence[ArrayLike],
        groups: ArrayLike | None = None,
    ) -> NARXRegressor:
        """Train open loop (teacher forcing) on one or more sequences.

        Args:
            U: Inputs ``(T, n_u)`` or a list of per-sequence arrays.
            Y: Outputs ``(T, n_y)`` or a list matching ``U``.
            groups: Episode label per sample for array inputs; lags never span two
                contiguous runs of labels unless ``respect_boundaries=False``.

        Returns:
            self.
        """
        in_d, fb_d = self._checked_delays()
        sequences = as_sequences(U, Y, groups)
        x, t = stack_lagged(sequences, in_d, fb_d, self.respect_boundaries)
        if x.shape[0] < 2:
            raise ShapeError("sequences are too short for the delays")
        self.estimator_ = BayesianMLPRegressor(
            hidden_layer_sizes=self.hidden, max_epochs=self.max_epochs, mu=self.mu,
            mu_dec=self.mu_dec, mu_inc=self.mu_inc, mu_max=self.mu_max, min_grad=self.min_grad,
            regularization=self.regularization, n_jobs=self.n_jobs,
            random_state=self.random_state, verbose=self.verbose,
        ).fit(x, t)
        self.max_delay_ = max(max(in_d), max(fb_d))
        self.n_inputs_, self.n_outputs_ = sequences[0][0].shape[1], sequences[0][1].shape[1]
        first_y = Y[0] if isinstance(Y, list | tuple) else Y
        self._y_1d = np.asarray(first_y).ndim == 1
        return self

    def _check(self, U: ArrayLike) -> FloatArray:
        if not hasattr(self, "estimator_"):
            raise NotFittedError("NARXRegressor is not fitted; call fit first")
        u = np.asarray(U, dtype=float)
        u = u[:, None] if u.ndim == 1 else u
        if u.ndim != 2 or u.shape[1] != self.n_inputs_ or not np.all(np.isfinite(u)):
            raise ShapeError(f"U must be finite with {self.n_inputs_} columns, got {u.shape}")
        return u

    def _shape_out(self, y: FloatArray) -> FloatArray:
        return y[:, 0] if self._y_1d else y

    def predict_open_loop(self, U: ArrayLike, Y: ArrayLike) -> FloatArray:
        """One-step-ahead predictions from MEASURED past outputs (series-parallel).

        Args:
            U: Inputs of one sequence, shape ``(T, n_u)``.
            Y: Measured outputs of the same sequence, shape ``(T, n_y)``.

        Returns:
            Shape ``(T, n_y)``; rows ``0 .. d-1`` copy ``Y`` (no history), the rest predict.
        """
        u = self._check(U)
        y = np.asarray(Y, dtype=float).reshape(u.shape[0], self.n_outputs_)
        in_d, fb_d = self._checked_delays()
        x, _ = lagged_features(u, y, in_d, fb_d)
        out = y.copy()
        pred = np.asarray(self.estimator_.predict(x))
        out[self.max_delay_ :] = pred.reshape(-1, self.n_outputs_)
        return self._shape_out(out)

    def predict_closed_loop(self, U: ArrayLike, y_init: ArrayLike) -> FloatArray:
        """Free-run simulation feeding back the model's OWN predictions (parallel mode).

        Args:
            U: Inputs of one sequence, shape ``(T, n_u)``.
            y_init: Initial outputs; only the first ``max_delay_`` rows are read, so a full
                ``(T, n_y)`` array may be passed.

        Returns:
            Shape ``(T, n_y)``; rows ``0 .. d-1`` are the initial condition.
        """
        u, d = self._check(U), self.max_delay_
        y0 = np.asarray(y_init, dtype=float)
        y0 = (y0[:, None] if y0.ndim == 1 else y0)[:d]
        if y0.shape != (d, self.n_outputs_) or not np.all(np.isfinite(y0)):
            raise ShapeError(f"y_init needs {d} finite rows of {self.n_outputs_} outputs")
        in_d, fb_d = self._checked_delays()
        y = np.empty((u.shape[0], self.n_outputs_))
        y[:d] = y0
        est = self.estimator_
        for t in range(d, u.shape[0]):
            row = np.concatenate([u[t - i] for i in in_d] + [y[t - j] for j in fb_d])
            y[t] = est._predict_2d(row[None, :])[0]
        return self._shape_out(y)
