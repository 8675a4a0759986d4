"""The joint-wise network: n sub-networks on their own joint's inputs, assembled into one."""

from __future__ import annotations

import numpy as np
import pytest

from phantom_ctrl.errors import ConfigError
from phantom_ctrl.learning.bayesian import BayesianMLPRegressor
from phantom_ctrl.learning.jointwise import fit_jointwise
from phantom_ctrl.learning.store import load_network, save_network

N = 3


@pytest.fixture(scope="module")
def data():
    rng = np.random.default_rng(0)
    K = 400
    X = np.concatenate([rng.normal(size=(K, 6)), rng.uniform(-1, 1, (K, N)),
                        rng.uniform(-0.5, 0.5, (K, N))], axis=1)
    v = X[:, 6 + N:]
    y = 0.3 * np.tanh(v / 0.05) + 0.1 * v ** 2 + rng.normal(0, 0.01, (K, N))  # per joint
    y[:, 1] += 0.2 * np.sin(2 * X[:, 6 + 1])  # joint 2 also depends on its own angle
    return X, y


@pytest.fixture(scope="module")
def model(data):
    inner = BayesianMLPRegressor(3, max_epochs=60, validation_fraction=0.0, random_state=0)
    return fit_jointwise(inner, ["q", "qdot", "tanh_qdot"], *data, joint_velocity_scale=0.05)


def test_each_output_depends_on_its_own_joint_only(model, data):
    X = data[0][:50].copy()
    base = model.predict(X)
    X[:, 6 + 2] += 0.3  # move joint 3's angle: only output 3 changes
    X[:, 6 + N + 2] += 0.1
    moved = model.predict(X)
    np.testing.assert_array_equal(moved[:, :2], base[:, :2])
    assert np.abs(moved[:, 2] - base[:, 2]).max() > 1e-3
    X[:, :6] += 1.0  # the task-space columns are not inputs
    np.testing.assert_array_equal(model.predict(X), moved)


def test_the_assembly_is_the_sub_networks_side_by_side(model, data):
    X, y = data
    err = y - model.predict(X)
    assert np.all(np.sqrt(np.mean(err ** 2, axis=0)) < 0.5 * np.sqrt(np.mean(y ** 2, axis=0)))
    mean, std = model.predict(X[:20], return_std=True)
    np.testing.assert_array_equal(mean, model.predict(X[:20]))
    assert np.all(std > 0) and np.all(np.isfinite(std))
    inner = model.estimator_
    assert inner.n_features_in_ == 3 * N and inner.n_outputs_ == N
    # the structural zeros carry no posterior variance: only the blocks' parameters do
    cov = np.asarray(inner.posterior_cov_)
    w1b = inner._layout.unpack(np.arange(inner.n_params_, dtype=float))[0]
    zero = w1b[:3, :-1][:, [c for c in range(3 * N) if c % N != 0]].astype(int).ravel()
    assert np.all(cov[zero][:, zero] == 0.0)


def test_it_is_stored_as_data_and_clipped_outside_its_range(model, data, tmp_path):
    save_network(model, tmp_path)
    loaded = load_network(tmp_path)
    X = data[0][:30]
    np.testing.assert_array_equal(loaded.predict(X), model.predict(X))
    far = X.copy()
    far[:, 6 + N:] *= 10.0  # velocities ten times the training range
    model.estimator_.clip_inputs_ = True
    try:
        edge = far.copy()
        edge[:, 6 + N:] = np.clip(edge[:, 6 + N:], data[0][:, 6 + N:].min(0),
                                  data[0][:, 6 + N:].max(0))
        np.testing.assert_allclose(model.predict(far), model.predict(edge), atol=1e-12)
        # ... and its std grows with the distance outside the range, joint by joint
        one = edge.copy()
        one[:, 6 + N + 1] = 10.0  # joint 2's velocity far outside its range
        s_edge, s_one = model.predict(edge, return_std=True)[1], model.predict(one,
                                                                                return_std=True)[1]
        assert np.all(s_one[:, 1] > 5.0 * s_edge[:, 1])
        np.testing.assert_array_equal(s_one[:, [0, 2]], s_edge[:, [0, 2]])
    finally:
        model.estimator_.clip_inputs_ = False


def test_task_features_are_refused(data):
    with pytest.raises(ConfigError, match="joint features only"):
        fit_jointwise(BayesianMLPRegressor(2), ["x", "qdot"], *data)
