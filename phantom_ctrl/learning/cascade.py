"""Cascade-forward network: MATLAB ``cascadeforwardnet(12, 'trainbr')`` (docs/algorithms.md §5).

The fNN of Fig. 1 plus direct input-to-output weights,
``y = W2 tanh(W1 x~ + b1) + W21 x~ + b2``: exactly ``n_out n_in`` more parameters (141 instead
of 123 for 6-12-3). The paper's cNN (§III-C) found no significant difference from the fNN.
"""

from __future__ import annotations

import numpy as np

from phantom_ctrl.learning.bayesian import BayesianMLPRegressor

__all__ = ["CascadeForwardRegressor"]


class CascadeForwardRegressor(BayesianMLPRegressor):
    """:class:`BayesianMLPRegressor` with ``direct_connection=True`` fixed.

    Takes the same arguments as :class:`BayesianMLPRegressor` except ``direct_connection``.
    The direct weights are in ``direct_coef_`` (shape ``(n_in, n_out)``).
    """

    def __init__(
        self, hidden_layer_sizes: int | tuple[int] = 12, max_epochs: int = 1000,
        mu: float = 0.005, mu_dec: float = 0.1, mu_inc: float = 10.0, mu_max: float = 1e10,
        min_grad: float = 1e-7, scale_inputs: bool = True, scale_outputs: bool = True,
        validation_fraction: float = 0.0, std_quantile: float = 0.99,
        regularization: bool = True,
        n_jobs: int | None = None, random_state: int | np.random.Generator | None = None,
        verbose: bool = False,
    ):
        super().__init__(
            hidden_layer_sizes=hidden_layer_sizes, max_epochs=max_epochs, mu=mu,
            mu_dec=mu_dec, mu_inc=mu_inc, mu_max=mu_max, min_grad=min_grad,
            scale_inputs=scale_inputs, scale_outputs=scale_outputs, direct_connection=True,
            validation_fraction=validation_fraction, std_quantile=std_quantile,
            regularization=regularization,
            n_jobs=n_jobs, random_state=random_state, verbose=verbose,
        )
