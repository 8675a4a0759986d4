import joblib
import numpy as np
import pytest
from sklearn.linear_model import LinearRegression

from phantom_ctrl.errors import ConfigError, NotFittedError, ShapeError
from phantom_ctrl.learning.features import (
    FEATURES,
    FeatureRegressor,
    feature_step,
    model_inputs,
    task_input_features,
    uses_joint_inputs,
)

JOINT = ("x", "xdot", "q", "qdot", "tanh_qdot")


def _X(rng, N=200):
    return np.concatenate([rng.uniform(-0.03, 0.03, (N, 3)), rng.uniform(-0.1, 0.1, (N, 3))], 1)


def _XQ(rng, N=200, n=2):
    """[x, ẋ, q, q̇] (N, 6 + 2n) of an n-joint arm."""
    return np.concatenate([_X(rng, N), rng.uniform(-1, 1, (N, n)), rng.uniform(-0.2, 0.2, (N, n))],
                          1)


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
        task_input_features(X, ["qddot"], 0.01)
    with pytest.raises(ShapeError):
        task_input_features(X[:, :3], ["x"], 0.01)
    with pytest.raises(NotFittedError):
        FeatureRegressor(LinearRegression()).predict(X)
    with pytest.raises(ConfigError):
        FeatureRegressor(None).fit(X, X[:, :3])


def test_joint_features_are_the_joint_columns_and_their_smooth_sign():
    n = 3
    X = _XQ(np.random.default_rng(4), 50, n)
    F = task_input_features(X, ["q", "x", "tanh_qdot", "qdot"], 0.01, 0.05)
    assert F.shape == (50, 3 * n + 3)  # n columns per joint block, 3 per task block
    np.testing.assert_array_equal(F[:, :n], X[:, 6:6 + n])
    np.testing.assert_array_equal(F[:, n:n + 3], X[:, :3])
    np.testing.assert_allclose(F[:, n + 3:2 * n + 3], np.tanh(X[:, 6 + n:] / 0.05), rtol=1e-15)
    np.testing.assert_array_equal(F[:, 2 * n + 3:], X[:, 6 + n:])


def test_compiled_feature_step_equals_the_batch_features_for_every_code():
    n = 2
    X = _XQ(np.random.default_rng(5), 4, n)
    codes = np.array([5, 0, 3, 2, 4, 1], dtype=np.int64)  # every FEATURES code, shuffled
    F = task_input_features(X, [FEATURES[c] for c in codes], 0.01, 0.03)
    out = np.empty(F.shape[1])
    for k in range(X.shape[0]):
        feature_step(codes, 0.01, 0.03, X[k, :3], X[k, 3:6], X[k, 6:6 + n], X[k, 6 + n:], out)
        np.testing.assert_array_equal(out, F[k])
    np.testing.assert_allclose(F[:, :n], np.tanh(X[:, 6 + n:] / 0.03), rtol=1e-15)


def test_input_contract_of_joint_and_task_models():
    rng = np.random.default_rng(6)
    n = 2
    XQ = _XQ(rng, 100, n)
    y = np.sin(XQ[:, 6:6 + n]) + 0.01 * np.tanh(XQ[:, 6 + n:] / 0.02)
    joint = FeatureRegressor(LinearRegression(), JOINT).fit(XQ, y)
    assert joint.n_joints_ == n and joint.joint_velocity_scale == 0.02
    assert uses_joint_inputs(joint) and joint.predict(XQ).shape == (100, n)
    with pytest.raises(ShapeError, match="q, qdot"):
        joint.predict(XQ[:, :6])  # a joint model needs [x, ẋ, q, q̇]
    with pytest.raises(ShapeError, match="2 joints"):
        joint.predict(_XQ(rng, 5, 3))
    with pytest.raises(ShapeError, match="6 \\+ 2n"):
        FeatureRegressor(LinearRegression(), JOINT).fit(XQ[:, :6], y)
    with pytest.raises(ShapeError):
        task_input_features(XQ[:, :7], ["x"], 0.01)  # 6 + an odd number of columns
    # a task model takes [x, ẋ] and ignores the joint columns of the full vector
    task = FeatureRegressor(LinearRegression(), ("x", "tanh_xdot")).fit(XQ[:, :6], y)
    assert task.n_joints_ == 0 and not uses_joint_inputs(task)
    np.testing.assert_array_equal(task.predict(XQ), task.predict(XQ[:, :6]))
    assert not uses_joint_inputs(LinearRegression())
    parts = XQ[:, :3], XQ[:, 3:6], XQ[:, 6:6 + n], XQ[:, 6 + n:]
    np.testing.assert_array_equal(model_inputs(joint, *parts), XQ)
    np.testing.assert_array_equal(model_inputs(task, *parts), XQ[:, :6])
    with pytest.raises(ConfigError, match="joint_velocity_scale"):
        FeatureRegressor(LinearRegression(), JOINT, joint_velocity_scale=0.0).fit(XQ, y)


def test_a_model_saved_before_joint_features_still_loads_and_predicts():
    X = _X(np.random.default_rng(7), 30)
    model = FeatureRegressor(LinearRegression(), ("x", "tanh_xdot")).fit(X, X[:, :3])
    old = model.__getstate__()
    del old["joint_velocity_scale"], old["n_joints_"]  # the attributes of an older version
    loaded = FeatureRegressor.__new__(FeatureRegressor)
    loaded.__setstate__(old)
    np.testing.assert_array_equal(loaded.predict(X), model.predict(X))
    assert loaded.get_params()["joint_velocity_scale"] == 0.02
