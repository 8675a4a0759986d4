import joblib
import numpy as np
import pytest
from sklearn.linear_model import LinearRegression

from phantom_ctrl.errors import ConfigError, NotFittedError, ShapeError
from phantom_ctrl.learning.features import FeatureRegressor, task_input_features


def _X(rng, N=200):
    return np.concatenate([rng.uniform(-0.03, 0.03, (N, 3)), rng.uniform(-0.1, 0.1, (N, 3))], 1)


def test_default_features_are_the_inputs():
    X = _X(np.random.default_rng(0))
    np.testing.assert_array_equal(task_input_features(X, ["x", "xdot"], 0.01), X)


def test_tanh_feature_is_a_smooth_velocity_sign():
    X = _X(np.random.default_rng(1))
    F = task_input_features(X, ["tanh_xdot"], 0.005)
    assert F.shape == (X.shape[0], 3)
    fast = np.abs(X[:, 3:]) > 0.05
    np.testing.assert_allclose(F[fast], np.sign(X[:, 3:][fast]), atol=1e-4)


def test_wrapper_learns_a_friction_step_a_linear_model_cannot(tmp_path):
    rng = np.random.default_rng(2)
    X = _X(rng, 2000)
    y = 0.003 * np.sign(X[:, 3:]) + 0.5 * X[:, :3]  # Coulomb step plus a position term
    plain = LinearRegression().fit(X, y)
    wrapped = FeatureRegressor(LinearRegression(), ("x", "xdot", "tanh_xdot"), 1e-3).fit(X, y)
    err_plain = np.abs(plain.predict(X) - y).mean()
    err_wrapped = np.abs(wrapped.predict(X) - y).mean()
    assert err_wrapped < 0.1 * err_plain
    path = tmp_path / "m.joblib"
    joblib.dump(wrapped, path)
    np.testing.assert_array_equal(joblib.load(path).predict(X), wrapped.predict(X))


def test_errors():
    X = _X(np.random.default_rng(3), 10)
    with pytest.raises(ConfigError):
        task_input_features(X, ["q"], 0.01)
    with pytest.raises(ShapeError):
        task_input_features(X[:, :3], ["x"], 0.01)
    with pytest.raises(NotFittedError):
        FeatureRegressor(LinearRegression()).predict(X)
    with pytest.raises(ConfigError):
        FeatureRegressor(None).fit(X, X[:, :3])
