"""Building the internal-disturbance regressor a config names."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

__all__ = ["ModelCfg", "make_regressor"]

Feature = Literal["x", "xdot", "tanh_xdot"]
_PAPER_FEATURES: list[Feature] = ["x", "xdot"]


class ModelCfg(BaseModel):
    """Which learned model to train, with ``hidden`` tanh units.

    ``bayesian``: the fNN with trainbr-style Bayesian regularisation (the paper's);
    ``mlp``: scikit-learn MLPRegressor (Adam, early stopping on a random 0.8/0.2 split);
    ``cascade``: the cNN with Bayesian regularisation.

    The defaults are the paper's protocol with MATLAB ``trainbr``'s defaults: a random
    0.8 / 0.2 split (``validation_fraction``, seeded by ``random_state``; the 20 % are the
    reported hold-out and calibrate the out-of-domain threshold) and 1000 epochs (with
    mu_max = 1e10 and min_grad = 1e-7 as stopping rules). ``validation_fraction`` is used by
    ``bayesian`` and ``cascade``; ``mlp`` keeps scikit-learn's early-stopping split.

    ``features``: the network inputs built from [x, ẋ] (:mod:`phantom_ctrl.learning.features`);
    the default ``[x, xdot]`` is the paper's, ``tanh_xdot`` adds tanh(ẋ / velocity_scale)
    (velocity_scale [m/s]), a smooth velocity sign for the friction step at ẋ = 0.
    """

    model_config = ConfigDict(extra="forbid", frozen=True)
    type: Literal["bayesian", "mlp", "cascade"] = "bayesian"
    hidden: int = Field(12, ge=1)
    max_epochs: int = Field(1000, ge=1)
    validation_fraction: float = Field(0.2, ge=0, lt=1)
    n_jobs: int = Field(1, ge=1)
    random_state: int = Field(0, ge=0)
    features: list[Feature] = Field(default_factory=lambda: _PAPER_FEATURES.copy(), min_length=1)
    velocity_scale: float = Field(0.005, gt=0)


def make_regressor(cfg: ModelCfg) -> Any:
    """An unfitted scikit-learn compatible regressor for X = [x, ẋ] → τ_int (features inside)."""
    from phantom_ctrl.learning import BayesianMLPRegressor, CascadeForwardRegressor, make_fnn
    from phantom_ctrl.learning.features import FeatureRegressor

    model: Any
    if cfg.type == "mlp":
        model = make_fnn(random_state=cfg.random_state, hidden=cfg.hidden,
                         max_iter=cfg.max_epochs)
    else:
        cls = BayesianMLPRegressor if cfg.type == "bayesian" else CascadeForwardRegressor
        model = cls(hidden_layer_sizes=cfg.hidden, max_epochs=cfg.max_epochs,
                    validation_fraction=cfg.validation_fraction, n_jobs=cfg.n_jobs,
                    random_state=cfg.random_state)
    if list(cfg.features) == ["x", "xdot"]:
        return model
    return FeatureRegressor(model, tuple(cfg.features), cfg.velocity_scale)
