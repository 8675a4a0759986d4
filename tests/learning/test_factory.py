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


class _Terminal:
    """A stand-in for stderr on a terminal: what tqdm draws is kept."""

    def __init__(self):
        self.text = ""

    def write(self, s):
        self.text += s

    def flush(self):
        pass

    def isatty(self):
        return True


@pytest.mark.parametrize("features", [["x", "xdot"], ["x", "xdot", "tanh_xdot"]])
def test_show_training_draws_the_epochs_with_e_d_and_gamma_and_is_switched_off(features,
                                                                              monkeypatch):
    from phantom_ctrl.learning.factory import show_training

    rng = np.random.default_rng(0)
    X, y = rng.normal(size=(200, 6)), rng.normal(size=(200, 3))
    terminal = _Terminal()
    monkeypatch.setattr("sys.stderr", terminal)
    model = show_training(make_regressor(ModelCfg(hidden=3, max_epochs=4, features=features)),
                          True)
    model.fit(X, y)
    show_training(model, False)
    drawn = terminal.text.replace("\r", "\n")
    assert "training" in drawn and "4/4" in drawn and "E_D=" in drawn and "γ=" in drawn
    nets = [m for m in (model, getattr(model, "estimator", None),
                        getattr(model, "estimator_", None)) if isinstance(m, BayesianMLPRegressor)]
    assert nets and not any(net.verbose for net in nets)  # the stored model does not draw
    terminal.text = ""
    make_regressor(ModelCfg(hidden=3, max_epochs=4, features=features)).fit(X, y)
    assert terminal.text == ""  # off by default
