"""Bayesian-regularised one-hidden-layer network: MATLAB ``fitnet(12, 'trainbr')`` as an estimator.

The paper's fNN (Fig. 1, Table I, §II-D): 12 tanh ("symmetric sigmoid") hidden units, a linear
output layer, mapminmax scaling of inputs and outputs to [-1, 1], Nguyen-Widrow initialisation
and Bayesian-regularisation training (docs/algorithms.md §4). ``direct_connection=True`` adds the
direct input-to-output weights of ``cascadeforwardnet`` (docs/algorithms.md §5).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.linalg
from joblib import effective_n_jobs
from numpy.typing import ArrayLike, NDArray
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.metrics import r2_score
from threadpoolctl import threadpool_limits

from phantom_ctrl.errors import ConfigError, ModelError, NotFittedError, ShapeError
from phantom_ctrl.learning.least_squares import NetLeastSquares
from phantom_ctrl.learning.mapminmax import MapMinMax
from phantom_ctrl.learning.network import NetLayout, TanhNetwork, initnw
from phantom_ctrl.learning.trainbr import TrainbrOptions, train_br

__all__ = ["BayesianMLPRegressor"]

FloatArray = NDArray[np.float64]


def _as_matrix(data: ArrayLike, name: str) -> FloatArray:
    """Return ``data`` as a finite 2-D float array (1-D becomes one column)."""
    arr = np.asarray(data, dtype=float)
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2 or arr.shape[0] == 0:
        raise ShapeError(f"{name} must be 1-D or 2-D with at least one row, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ShapeError(f"{name} contains NaN or inf")
    return arr


def _cholesky(hessian: FloatArray, alpha: float) -> FloatArray:
    """Lower Cholesky factor of a Hessian that is positive definite up to round-off.

    An output fitted almost exactly has a huge noise precision, and the round-off of its
    J_oᵀJ_o can then exceed 2 alpha; a jitter of up to 1e-10 of the largest diagonal entry is
    added before giving up.
    """
    scale = float(np.max(np.diag(hessian)))
    for jitter in (0.0, 1e-14, 1e-12, 1e-10):
        try:
            return scipy.linalg.cholesky(hessian + jitter * scale * np.eye(hessian.shape[0]),
                                         lower=True, check_finite=False)
        except (np.linalg.LinAlgError, ValueError):
            continue
    raise ModelError("the Hessian of the regularised objective is not positive definite at "
                     f"the solution (alpha = {alpha:.3g})")


def _read_only(arr: FloatArray) -> FloatArray:
    out = np.array(arr, dtype=float)
    out.setflags(write=False)
    return out


class BayesianMLPRegressor(RegressorMixin, BaseEstimator):
    """One-hidden-layer tanh network trained with MATLAB's ``trainbr``.

    The objective is ``F = beta E_D + alpha E_W``; ``E_D`` is the sum of squared errors in the
    ORIGINAL target units (MATLAB's default ``normalization='none'``), so outputs with larger
    ranges weigh more. trainbr never early-stops: ``validation_fraction > 0`` only holds out
    a random subset (drawn from ``random_state``) and reports ``validation_score_`` (R^2).

    Args:
        hidden_layer_sizes: Number of tanh hidden units (one hidden layer); an int or a
            1-tuple.
        max_epochs: Epoch limit.
        mu: Initial Levenberg-Marquardt damping.
        mu_dec: Damping factor after an accepted step.
        mu_inc: Damping factor after a rejected step.
        mu_max: Stop when the damping reaches this value.
        min_grad: Stop when the gradient norm of ``F`` falls below this value.
        scale_inputs: Map every input column to [-1, 1] (mapminmax) before the network.
        scale_outputs: Train the network on outputs mapped to [-1, 1]; errors stay in target
            units.
        direct_connection: Add direct input-to-output weights (cascade-forward network).
        validation_fraction: Fraction of samples held out for ``validation_score_``, in [0, 1)
            (the paper: 0.2); the held-out rows also calibrate ``std_threshold_``.
        std_quantile: Quantile of the predictive std on the held-out rows (the training rows
            without a hold-out) that sets ``std_threshold_``, in (0, 1).
        regularization: False trains with plain LM (``trainlm``; ``alpha = 0``), for
            comparison.
        n_jobs: Threads that run the forward pass and accumulate ``J^T J``, one block of rows
            each (joblib convention: None is 1, -1 is all CPUs); match it to the physical
            cores. Results do not depend on it beyond floating-point summation order. During
            training BLAS is limited to one thread (``threadpoolctl``; restored afterwards),
            because OpenBLAS threading is far slower than single-threaded BLAS on these
            small matrices.
        random_state: Seed or ``numpy.random.Generator`` for the split and initialisation.
        verbose: Show the training epochs on a progress bar (with ``E_D`` and γ) on stderr
            when it is a terminal.

    Attributes:
        gamma_: Effective number of parameters ``gamma``.
        alpha_: Weight-decay hyper-parameter.
        beta_: Inverse noise-variance hyper-parameter [1/target-unit^2].
        noise_std_: Noise standard deviation ``1 / sqrt(2 beta)`` [target units]. With several
            outputs it is ONE pooled value over all outputs (trainbr has a single beta).
        n_params_: Number of weights and biases ``n``.
        n_epochs_: Epochs run.
        loss_curve_: ``E_D`` [target-unit^2] at the start and after each epoch.
        stop_reason_: ``"max_epochs"``, ``"goal"``, ``"min_grad"`` or ``"mu_max"``.
        coefs_: ``[W1 (n_in, H), W2 (H, n_out)]`` acting on scaled values (read-only).
        intercepts_: ``[b1 (H,), b2 (n_out,)]`` (read-only).
        direct_coef_: ``W21 (n_in, n_out)`` or None without the direct connection.
        x_map_: Fitted input :class:`MapMinMax`.
        y_map_: Fitted output :class:`MapMinMax`.
        validation_score_: R^2 on the held-out samples, or None.
        validation_rmse_: RMSE per output on the held-out samples [target units], or None.
        n_train_rows_: Number of samples the network was fitted on.
        n_features_in_: Number of inputs.
        n_outputs_: Number of outputs.
        hessian_cholesky_: Lower Cholesky factor L (n_params, n_params) of the Gauss-Newton
            Hessian ``A = 2 (sum_o beta_o J_o^T J_o + alpha I)`` of the regularised objective
            at the solution, ``beta_o = 1 / (2 output_noise_var_[o])`` (trainbr's
            ``2 (beta J^T J + alpha I)`` when the outputs' noise is equal); the Laplace
            posterior of the weights is N(w, A^-1). None with ``regularization=False``.
        posterior_cov_: The weight-posterior covariance ``A^-1`` (n_params, n_params), what
            :func:`network_std_step` takes; None with ``regularization=False``.
        output_noise_var_: Noise variance per output [target-unit^2] at the solution,
            ``E_D,o / (N - gamma / n_out)`` (trainbr's pooled ``1 / (2 beta)`` split by
            output; 0 for a constant output); None without regularisation.
        std_threshold_: Out-of-domain threshold per output [target units]: the
            ``std_quantile`` quantile of the predictive std on the held-out rows; None
            without regularisation.
    """

    def __init__(
        self, hidden_layer_sizes: int | tuple[int] = 12, max_epochs: int = 1000,
        mu: float = 0.005, mu_dec: float = 0.1, mu_inc: float = 10.0, mu_max: float = 1e10,
        min_grad: float = 1e-7, scale_inputs: bool = True, scale_outputs: bool = True,
        direct_connection: bool = False, validation_fraction: float = 0.0,
        std_quantile: float = 0.99, regularization: bool = True, n_jobs: int | None = None,
        random_state: int | np.random.Generator | None = None, verbose: bool = False,
    ):
        self.hidden_layer_sizes = hidden_layer_sizes
        self.max_epochs = max_epochs
        self.mu = mu
        self.mu_dec = mu_dec
        self.mu_inc = mu_inc
        self.mu_max = mu_max
        self.min_grad = min_grad
        self.scale_inputs = scale_inputs
        self.scale_outputs = scale_outputs
        self.direct_connection = direct_connection
        self.validation_fraction = validation_fraction
        self.std_quantile = std_quantile
        self.regularization = regularization
        self.n_jobs = n_jobs
        self.random_state = random_state
        self.verbose = verbose
        self._check_params()

    def __sklearn_tags__(self) -> Any:
        tags = super().__sklearn_tags__()
        tags.target_tags.multi_output = True
        return tags

    def _n_hidden(self) -> int:
        size = self.hidden_layer_sizes
        if isinstance(size, tuple | list):
            if len(size) != 1:
                raise ConfigError(f"exactly one hidden layer is supported, got {size!r}")
            size = size[0]
        if isinstance(size, bool) or not isinstance(size, int | np.integer) or size < 1:
            raise ConfigError(f"hidden_layer_sizes must be a positive int, got {size!r}")
        return int(size)

    def _check_params(self) -> None:
        self._n_hidden()
        if not 0.0 <= self.validation_fraction < 1.0:
            raise ConfigError(f"validation_fraction must be in [0, 1), got "
                              f"{self.validation_fraction!r}")
        if not 0.0 < self.std_quantile < 1.0:
            raise ConfigError(f"std_quantile must be in (0, 1), got {self.std_quantile!r}")
        if self.max_epochs < 0 or self.mu <= 0 or self.mu_max <= 0:
            raise ConfigError("max_epochs must be >= 0 and mu, mu_max > 0")
        if not (0 < self.mu_dec < 1 < self.mu_inc):
            raise ConfigError(f"need 0 < mu_dec < 1 < mu_inc, got {self.mu_dec}, {self.mu_inc}")

    def _options(self) -> TrainbrOptions:
        return TrainbrOptions(
            max_epochs=int(self.max_epochs), mu=self.mu, mu_dec=self.mu_dec,
            mu_inc=self.mu_inc, mu_max=self.mu_max, min_grad=self.min_grad,
            regularization=self.regularization, verbose=self.verbose,
        )

    def fit(self, X: ArrayLike, y: ArrayLike) -> BayesianMLPRegressor:
        """Fit the network with trainbr.

        Args:
            X: Inputs, shape ``(n_samples, n_features)``.
            y: Targets, shape ``(n_samples,)`` or ``(n_samples, n_outputs)``.

        Returns:
            self.
        """
        self._check_params()
        x_all, t_all = _as_matrix(X, "X"), _as_matrix(y, "y")
        if x_all.shape[0] != t_all.shape[0]:
            raise ShapeError(f"X has {x_all.shape[0]} rows but y has {t_all.shape[0]}")
        self._y_1d = np.ndim(y) == 1
        rng = np.random.default_rng(self.random_state)
        train, val = self._split(x_all.shape[0], rng)
        x, t = x_all[train], t_all[train]
        self.x_map_ = MapMinMax.fit(x) if self.scale_inputs else MapMinMax.identity(x.shape[1])
        self.y_map_ = MapMinMax.fit(t) if self.scale_outputs else MapMinMax.identity(t.shape[1])
        layout = NetLayout(x.shape[1], self._n_hidden(), t.shape[1], bool(self.direct_connection))
        n_terms = x.shape[0] * int(np.count_nonzero(~self.y_map_.constant))
        w0 = initnw(layout, rng)
        with NetLeastSquares(layout, self.x_map_.transform(x), t, np.asarray(self.y_map_.gain),
                             np.asarray(self.y_map_.offset),
                             int(effective_n_jobs(self.n_jobs))) as problem:
            with threadpool_limits(limits=1, user_api="blas"):
                result = train_br(problem, w0, n_terms, self._options())
            self._store(layout, result)
            self._store_posterior(result, problem, x, t, x_all[val] if val.size > 1 else x)
        if val.size > 1:
            e_val = t_all[val] - self._predict_2d(x_all[val])
            self.validation_score_ = float(r2_score(t_all[val], t_all[val] - e_val))
            self.validation_rmse_ = _read_only(np.sqrt(np.mean(e_val**2, axis=0)))
        else:
            self.validation_score_ = self.validation_rmse_ = None  # type: ignore[assignment]
        self.n_train_rows_ = int(train.size)
        return self

    def _split(self, n: int, rng: np.random.Generator) -> tuple[NDArray[np.intp], ...]:
        """Random train/validation indices (validation empty when the fraction is 0)."""
        n_val = int(round(self.validation_fraction * n))
        if n_val == 0:
            return np.arange(n), np.arange(0)
        if n - n_val < 2:
            raise ShapeError(f"validation_fraction leaves {n - n_val} training samples")
        perm = rng.permutation(n)
        return np.sort(perm[n_val:]), np.sort(perm[:n_val])

    def _store(self, layout: NetLayout, result: Any) -> None:
        self._layout, self._w = layout, _read_only(result.w)
        w1b, w2b = layout.unpack(self._w)
        n_h = layout.n_hidden
        self.coefs_ = [_read_only(w1b[:, :-1].T), _read_only(w2b[:, :n_h].T)]
        self.intercepts_ = [_read_only(w1b[:, -1]), _read_only(w2b[:, n_h])]
        self.direct_coef_ = _read_only(w2b[:, n_h + 1 :].T) if layout.direct else None
        self.gamma_, self.alpha_, self.beta_ = result.gamma, result.alpha, result.beta
        self.noise_std_ = float(1.0 / np.sqrt(2.0 * result.beta))
        self.n_params_, self.n_epochs_ = layout.n_params, result.n_epochs
        self.loss_curve_ = _read_only(result.loss_curve)
        self.stop_reason_ = result.stop_reason
        self.n_features_in_, self.n_outputs_ = layout.n_in, layout.n_out

    def _store_posterior(
        self, result: Any, problem: NetLeastSquares, x: FloatArray, t: FloatArray,
        x_cal: FloatArray,
    ) -> None:
        """The Laplace approximation at the solution and the calibrated std threshold.

        trainbr pools one beta over all outputs; the posterior here weights each output by its
        own noise precision ``beta_o = 1 / (2 sigma_o^2)`` (``J^T J`` from the last epoch's Gram
        sums with the output gains scaled by ``sqrt(2 beta_o)``), so outputs with different noise
        levels each get a calibrated std. With equal noise it is trainbr's ``A``.
        """
        if not self.regularization:
            self.hessian_cholesky_ = self.posterior_cov_ = None
            self.output_noise_var_ = self.std_threshold_ = None
            return
        layout, w, gain = self._layout, self._w, np.asarray(self.y_map_.gain)
        e = t - self._predict_2d(x)
        active = ~self.y_map_.constant
        dof = max(x.shape[0] - result.gamma / max(int(active.sum()), 1), 1.0)
        noise_var = np.where(active, np.einsum("ij,ij->j", e, e) / dof, 0.0)
        self.output_noise_var_ = _read_only(noise_var)
        weight = np.sqrt(np.divide(1.0, noise_var, out=np.zeros_like(noise_var),
                                   where=noise_var > 0))
        jtj = problem.jtj(w, gain * weight)  # the last epoch's Gram sums, no pass over the rows
        hessian = jtj + 2.0 * result.alpha * np.eye(layout.n_params)  # 2 (Σ β_o J_oᵀJ_o + α I)
        chol = _cholesky(0.5 * (hessian + hessian.T), result.alpha)
        self.hessian_cholesky_ = _read_only(chol)
        r = scipy.linalg.solve_triangular(chol, np.eye(layout.n_params), lower=True)
        self.posterior_cov_ = _read_only(r.T @ r)  # A⁻¹ = L⁻ᵀ L⁻¹, symmetric PSD
        std = self.tanh_network().std_many(x_cal, self.posterior_cov_, noise_var)
        self.std_threshold_ = _read_only(np.quantile(std, self.std_quantile, axis=0))

    def _predict_std_2d(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Mean and predictive std in target units (compiled :func:`network_std_step`)."""
        if getattr(self, "hessian_cholesky_", None) is None:
            raise ModelError("return_std needs the Bayesian posterior; this network was "
                             "trained with regularization=False")
        cov, noise = self.posterior_cov_, self.output_noise_var_
        assert cov is not None and noise is not None  # fitted with the posterior (above)
        return self.tanh_network().predict_std(x, cov, noise)

    @property
    def is_fitted(self) -> bool:
        """Whether :meth:`fit` has run."""
        return hasattr(self, "_w")

    @property
    def single_output(self) -> bool:
        """Whether it was fitted on a 1-d target (``predict`` then returns a 1-d array)."""
        return bool(getattr(self, "_y_1d", False))

    def tanh_network(self) -> TanhNetwork:
        """The fitted network as plain arrays (:class:`TanhNetwork`), e.g. for compiled use.

        Raises:
            NotFittedError: Before :meth:`fit`.
        """
        if not hasattr(self, "_w"):
            raise NotFittedError(f"{type(self).__name__} is not fitted; call fit first")
        return TanhNetwork.from_packed(self._layout, self._w, self.x_map_, self.y_map_,
                                       bool(getattr(self, "clip_inputs_", False)))

    def _predict_2d(self, x: FloatArray) -> FloatArray:
        """Predict in target units from a validated 2-D input (no checks; fast path).

        The compiled forward pass of :meth:`tanh_network` (:func:`network_step`), the one the
        1 kHz loop evaluates.
        """
        net = self.__dict__.get("_net")
        if (net is None or net[0] is not self._w
                or net[1].clip != bool(getattr(self, "clip_inputs_", False))):
            net = self.__dict__["_net"] = (self._w, self.tanh_network())
        return net[1].predict(x)

    def predict(
        self, X: ArrayLike, return_std: bool = False
    ) -> FloatArray | tuple[FloatArray, FloatArray]:
        """Predict targets, optionally with the predictive std of the evidence framework.

        The std per output is sqrt(σ²_o + g_oᵀ A⁻¹ g_o): noise plus the weight-posterior term
        of the Laplace approximation, g_o = ∂y_o/∂w in target units (docs/algorithms.md,
        "Predictive std of the Bayesian network").

        Args:
            X: Inputs, shape ``(n_samples, n_features_in_)``.
            return_std: Also return the predictive std (scikit-learn's ``BayesianRidge``
                convention).

        Returns:
            Predictions in target units, 1-D if the network was fitted on 1-D ``y``; with
            ``return_std`` the tuple ``(mean, std)`` of equal shapes [target units].

        Raises:
            NotFittedError: Before :meth:`fit`.
            ShapeError: On a wrong number of input columns or non-finite inputs.
            ModelError: ``return_std`` on a network trained without regularisation.
        """
        if not hasattr(self, "_w"):
            raise NotFittedError(f"{type(self).__name__} is not fitted; call fit first")
        x = _as_matrix(X, "X")
        if x.shape[1] != self.n_features_in_:
            raise ShapeError(f"X has {x.shape[1]} columns, expected {self.n_features_in_}")
        if return_std:
            out, std = self._predict_std_2d(x)
            return (out[:, 0], std[:, 0]) if self._y_1d else (out, std)
        out = self._predict_2d(x)
        return out[:, 0] if self._y_1d else out
