"""make_regressor: the model a ModelCfg names, with its input features."""

import numpy as np
import pytest
from pydantic import ValidationError

from phantom_ctrl.learning import BayesianMLPRegressor, CascadeForwardRegressor
from phantom_ctrl.learning.factory import ModelCfg, make_regressor
from phantom_ctrl.learning.features import FeatureRegressor

# toy fits of the small networks meet near-singular Levenberg-Marquardt steps
pytestmark = pytest.mark.filterwarnings("ignore::scipy.linalg.LinAlgWarning")



@pytest.mark.parametrize("kind, cls", [("bayesian", BayesianMLPRegressor),
                                       ("cascade", CascadeForwardRegressor)])
def test_default_features_give_the_bare_network(kind, cls):
    model = make_regressor(ModelCfg(type=kind, hidden=4, max_epochs=3))
    assert type(model) is cls and model.hidden_layer_sizes == 4


def test_tanh_xdot_wraps_the_network_and_fits_a_friction_step():
    cfg = ModelCfg(hidden=4, max_epochs=60, features=["x", "xdot", "tanh_xdot"],
                   velocity_scale=0.002)
    model = make_regressor(cfg)
    assert isinstance(model, FeatureRegressor) and model.velocity_scale == 0.002
    rng = np.random.default_rng(1)
    X = rng.uniform(-1, 1, (400, 6)) * [0.02, 0.02, 0.02, 0.05, 0.05, 0.05]
    y = 3e-3 * np.sign(X[:, 3:])  # Coulomb-like step in each velocity
    pred = model.fit(X, y).predict(X)
    assert pred.shape == (400, 3)
    # away from the step the smooth sign resolves it: errors far below the step height
    away = np.abs(X[:, 3:]) > 0.01
    assert np.abs(pred - y)[away].max() < 0.3e-3


def test_unknown_feature_is_rejected():
    with pytest.raises(ValidationError, match="features"):
        ModelCfg(features=["qddot"])
    with pytest.raises(ValidationError, match="joint_velocity_scale"):
        ModelCfg(joint_velocity_scale=0.0)


def test_joint_features_wrap_the_network_with_their_velocity_scale():
    cfg = ModelCfg(hidden=2, max_epochs=3, features=["x", "xdot", "q", "tanh_qdot"],
                   joint_velocity_scale=0.05)
    model = make_regressor(cfg)
    assert isinstance(model, FeatureRegressor) and model.joint_velocity_scale == 0.05
    assert ModelCfg().joint_velocity_scale == 0.02
    X = np.random.default_rng(0).uniform(-0.05, 0.05, (40, 6 + 2 * 2))  # [x, ẋ, q, q̇], n = 2
    assert model.fit(X, X[:, 6:8]).predict(X).shape == (40, 2) and model.n_joints_ == 2
