"""Building the internal-disturbance regressor a config names."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator

__all__ = ["ModelCfg", "make_regressor", "show_training"]

Feature = Literal["x", "xdot", "tanh_xdot", "q", "qdot", "tanh_qdot"]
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

    ``features``: the network inputs (:mod:`phantom_ctrl.learning.features`); the default
    ``[x, xdot]`` is the paper's, ``tanh_xdot`` adds tanh(ẋ / velocity_scale)
    (velocity_scale [m/s]), a smooth velocity sign for the friction step at ẋ = 0. The joint
    features ``q`` [rad], ``qdot`` [rad/s] and ``tanh_qdot`` = tanh(q̇ / joint_velocity_scale)
    (``joint_velocity_scale`` [rad/s], default 0.02) make the model take
    X = [x, ẋ, q, q̇] (N, 6 + 2n) instead of [x, ẋ] (N, 6).

    ``structure``: ``full`` (every input reaches every output, the paper's) or ``joint`` (one
    network of ``hidden`` units per joint on that joint's own joint features, assembled into
    one: :mod:`phantom_ctrl.learning.jointwise`; trained by ``python -m phantom_ctrl.learn``).
    ``clip_inputs``: the normalised inputs are clipped to the training range [−1, 1], so
    outside its data the network holds its edge value instead of extrapolating (a Bayesian
    network trained by ``python -m phantom_ctrl.learn``; the paper's networks do not clip).
    """

    model_config = ConfigDict(extra="forbid", frozen=True)
    type: Literal["bayesian", "mlp", "cascade"] = "bayesian"
    hidden: int = Field(12, ge=1)
    max_epochs: int = Field(1000, ge=1)
    validation_fraction: float = Field(0.2, ge=0, lt=1)
    n_jobs: int = Field(-1, ge=-1, description="training threads; -1 = one per CPU")
    random_state: int = Field(0, ge=0)
    features: list[Feature] = Field(default_factory=lambda: _PAPER_FEATURES.copy(), min_length=1)
    velocity_scale: float = Field(0.005, gt=0, description="v0 of tanh_xdot [m/s]")
    joint_velocity_scale: float = Field(
        0.02, gt=0, description="v0 of tanh_qdot = tanh(q̇ / v0) [rad/s]")
    structure: Literal["full", "joint"] = "full"
    clip_inputs: bool = False

    @field_validator("n_jobs")
    @classmethod
    def _threads(cls, v: int) -> int:
        if v == 0:
            raise ValueError("n_jobs: 0 threads; use -1 (one per CPU) or a count ≥ 1")
        return v


def make_regressor(cfg: ModelCfg) -> Any:
    """An unfitted scikit-learn compatible regressor X → τ_int (features inside).

    X is [x, ẋ] (N, 6), or [x, ẋ, q, q̇] (N, 6 + 2n) when ``cfg.features`` has a joint feature.
    """
    from phantom_ctrl.errors import ConfigError
    from phantom_ctrl.learning import BayesianMLPRegressor, CascadeForwardRegressor, make_fnn
    from phantom_ctrl.learning.features import FeatureRegressor

    if cfg.structure != "full" or cfg.clip_inputs:
        raise ConfigError("model.structure 'joint' and model.clip_inputs are options of python "
                          "-m phantom_ctrl.learn (phantom_ctrl.learning.jointwise)")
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
    return FeatureRegressor(model, tuple(cfg.features), cfg.velocity_scale,
                            cfg.joint_velocity_scale)


def show_training(model: Any, on: bool) -> Any:
    """Switch the training progress bar of the package's networks in ``model``; returns it.

    The bar (epochs, E_D, γ: :func:`~phantom_ctrl.learning.trainbr.train_br`) is the
    networks' ``verbose``; this reaches the network itself, a FeatureRegressor's inner one and
    its fitted copy. Other models (scikit-learn's MLP, NARX) are left as they are. Switch it
    off after fitting, so that the stored model does not carry it.
    """
    from phantom_ctrl.learning import BayesianMLPRegressor

    for net in (model, getattr(model, "estimator", None), getattr(model, "estimator_", None)):
        if isinstance(net, BayesianMLPRegressor):
            net.verbose = bool(on)
    return model
