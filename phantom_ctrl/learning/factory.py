"""Building the internal-disturbance regressor a config names."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

__all__ = ["ModelCfg", "make_regressor"]


class ModelCfg(BaseModel):
    """Which learned model to train, with ``hidden`` tanh units.

    ``bayesian``: the fNN with trainbr-style Bayesian regularisation (the paper's);
    ``mlp``: scikit-learn MLPRegressor (Adam, early stopping on a random 0.8/0.2 split);
    ``cascade``: the cNN with Bayesian regularisation.
    """

    model_config = ConfigDict(extra="forbid", frozen=True)
    type: Literal["bayesian", "mlp", "cascade"] = "bayesian"
    hidden: int = Field(12, ge=1)
    max_epochs: int = Field(300, ge=1)
    random_state: int = Field(0, ge=0)


def make_regressor(cfg: ModelCfg) -> Any:
    """An unfitted scikit-learn compatible regressor for X = [x, ẋ] → τ_int."""
    from phantom_ctrl.learning import BayesianMLPRegressor, CascadeForwardRegressor, make_fnn

    if cfg.type == "mlp":
        return make_fnn(random_state=cfg.random_state, hidden=cfg.hidden,
                        max_iter=cfg.max_epochs)
    cls = BayesianMLPRegressor if cfg.type == "bayesian" else CascadeForwardRegressor
    return cls(hidden_layer_sizes=cfg.hidden, max_epochs=cfg.max_epochs,
               random_state=cfg.random_state)
