"""Factories for the paper's feed-forward network (fNN, Fig. 1 and Table I).

Two variants: :func:`make_bayesian_fnn` is the paper's network (trainbr), and
:func:`make_fnn` is the nearest stock scikit-learn model (``MLPRegressor`` with Adam and early
stopping on a random 0.8/0.2 division, Table I), with min-max scaling of inputs and outputs to
[-1, 1] as MATLAB's mapminmax.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from sklearn.compose import TransformedTargetRegressor
from sklearn.neural_network import MLPRegressor
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import MinMaxScaler

from phantom_ctrl.learning.bayesian import BayesianMLPRegressor

__all__ = ["make_fnn", "make_bayesian_fnn"]


def make_fnn(
    random_state: int | np.random.RandomState | None = None, hidden: int = 12, **kw: Any
) -> Pipeline:
    """Stock scikit-learn fNN: scale inputs, tanh MLP, scale outputs.

    ``Pipeline([MinMaxScaler(-1, 1), TransformedTargetRegressor(MLPRegressor,
    MinMaxScaler(-1, 1))])``. The MLP stops early on a random 20 % validation split
    (Table I: trainRatio 0.8, valRatio 0.2).

    Args:
        random_state: Seed for the MLP initialisation and the validation split.
        hidden: Number of tanh hidden units (Table I: 12).
        **kw: Further :class:`~sklearn.neural_network.MLPRegressor` arguments; they override
            the defaults (``max_iter=2000``).

    Returns:
        An unfitted pipeline; ``fit(X, y)`` with y 1-D or 2-D.
    """
    params: dict[str, Any] = {
        "hidden_layer_sizes": (hidden,), "activation": "tanh", "early_stopping": True,
        "validation_fraction": 0.2, "max_iter": 2000, "random_state": random_state,
    }
    params.update(kw)
    mlp = TransformedTargetRegressor(
        regressor=MLPRegressor(**params), transformer=MinMaxScaler(feature_range=(-1, 1))
    )
    return Pipeline([("scale", MinMaxScaler(feature_range=(-1, 1))), ("mlp", mlp)])


def make_bayesian_fnn(
    random_state: int | np.random.Generator | None = None, **kw: Any
) -> BayesianMLPRegressor:
    """The paper's fNN: 12 tanh units, trainbr, mapminmax, random 0.8/0.2 division.

    With MATLAB R2012a+ trainbr the validation part is divided off but never used to stop
    (docs/algorithms.md §4), so training sees 80 % of the data; the other 20 % give
    ``validation_score_``. All cores accumulate ``J^T J`` (``n_jobs=-1``).

    Args:
        random_state: Seed for the division and the Nguyen-Widrow initialisation.
        **kw: :class:`BayesianMLPRegressor` arguments overriding these defaults.

    Returns:
        An unfitted :class:`BayesianMLPRegressor`.
    """
    params: dict[str, Any] = {"hidden_layer_sizes": 12, "validation_fraction": 0.2,
                              "n_jobs": -1}
    params.update(kw)
    return BayesianMLPRegressor(random_state=random_state, **params)
