"""Small real models of every exportable kind, trained in well under a second each."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from phantom_ctrl.learning import BayesianMLPRegressor, make_fnn
from phantom_ctrl.learning.factory import ModelCfg, make_regressor

# Task-space box of the training data: x [m], ẋ [m/s].
BOX = np.array([0.05, 0.05, 0.05, 0.1, 0.1, 0.1])


def smooth_torque(X: np.ndarray) -> np.ndarray:
    """A smooth stand-in for τ_int (N, 3) [N·m], with a friction-like step in ẋ."""
    return np.column_stack([
        0.3 * np.sin(20 * X[:, 0]) + 0.5 * np.tanh(40 * X[:, 3]),
        0.2 * np.cos(15 * X[:, 1]) * X[:, 4] / 0.1,
        0.4 * X[:, 2] / 0.05 - 0.3 * np.tanh(50 * X[:, 5]),
    ])


def training_inputs(n: int = 300, seed: int = 1) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1.0, 1.0, (n, 6)) * BOX


# Joint-space box of the joint models' training data (3 joints): q [rad], q̇ [rad/s].
JOINT_BOX = np.array([0.5, 0.5, 0.5, 0.1, 0.1, 0.1])


def joint_training_data(n: int = 300, seed: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """[x, ẋ, q, q̇] (n, 12) and a τ with joint-angle and joint-friction terms (n, 3)."""
    X = training_inputs(n, seed)
    Q = np.random.default_rng(seed + 10).uniform(-1.0, 1.0, (n, 6)) * JOINT_BOX
    y = smooth_torque(X) + 0.2 * np.sin(4 * Q[:, :3]) + 0.1 * np.tanh(Q[:, 3:] / 0.02)
    return np.hstack([X, Q]), y


def probe_inputs(n_in: int, seed: int = 2) -> np.ndarray:
    """Random inputs up to 3x outside the training box, plus its corners' extremes."""
    scale = {6: BOX, 12: np.concatenate([BOX, JOINT_BOX])}.get(n_in, np.full(n_in, 0.05))
    rng = np.random.default_rng(seed)
    return np.vstack([rng.uniform(-3.0, 3.0, (40, n_in)) * scale, scale, -scale, 0 * scale])


def _fit(model, X, y):
    with warnings.catch_warnings():  # the MLP's few iterations do not converge, by design
        warnings.simplefilter("ignore")
        return model.fit(X, y)


def _narrow_single_output():
    """4 inputs (one constant during training) → 1 output fitted on a 1-d target."""
    X = training_inputs()[:, :4].copy()
    X[:, 2] = 0.01
    model = BayesianMLPRegressor(hidden_layer_sizes=4, max_epochs=20, random_state=0)
    return _fit(model, X, smooth_torque(training_inputs())[:, 0])


def build(kind: str):
    """A fitted model of ``kind`` (the framework's factory where it makes it)."""
    X, y = training_inputs(), smooth_torque(training_inputs())
    if kind == "narrow_single_output":
        return _narrow_single_output()
    if kind == "mlp_two_layers":
        return _fit(make_fnn(random_state=0, hidden_layer_sizes=(6, 5), max_iter=80), X, y)
    cfg = {
        "fnn": ModelCfg(type="bayesian", hidden=6, max_epochs=30),
        "cnn": ModelCfg(type="cascade", hidden=6, max_epochs=30),
        "mlp": ModelCfg(type="mlp", hidden=6, max_epochs=80),
        "fnn_tanh_xdot": ModelCfg(hidden=5, max_epochs=30, features=["x", "xdot", "tanh_xdot"]),
        "cnn_x_tanh_xdot": ModelCfg(type="cascade", hidden=4, max_epochs=30,
                                    features=["x", "tanh_xdot"]),
        "fnn_joint": ModelCfg(hidden=5, max_epochs=30,
                              features=["x", "xdot", "q", "qdot", "tanh_qdot"]),
        "cnn_xdot_tanh_qdot_q": ModelCfg(type="cascade", hidden=4, max_epochs=30,
                                         features=["xdot", "tanh_qdot", "q"],
                                         joint_velocity_scale=0.05),
    }[kind]
    if kind in JOINT_KINDS:
        X, y = joint_training_data()
    return _fit(make_regressor(cfg), X, y)


JOINT_KINDS = ["fnn_joint", "cnn_xdot_tanh_qdot_q"]
KINDS = ["fnn", "cnn", "mlp", "mlp_two_layers", "fnn_tanh_xdot", "cnn_x_tanh_xdot",
         "narrow_single_output", *JOINT_KINDS]


def pytest_generate_tests(metafunc):
    if "kind" in metafunc.fixturenames:
        metafunc.parametrize("kind", KINDS)


@pytest.fixture(scope="session")
def models():
    """``models(kind)``: the fitted model of that kind, trained once per session."""
    cache: dict = {}

    def get(kind: str):
        if kind not in cache:
            cache[kind] = build(kind)
        return cache[kind]

    return get


def _assert_reproduces(got: np.ndarray, want: np.ndarray) -> None:
    """Agreement to 1e-12, relative to each value and to the output's scale [N·m]."""
    want = np.asarray(want, dtype=float).reshape(got.shape)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * np.abs(want).max())


@pytest.fixture
def reproduces():
    """``reproduces(got, want)``: assert agreement to 1e-12."""
    return _assert_reproduces


@pytest.fixture
def probe():
    """``probe(n_in)``: random inputs up to 3x outside the training box."""
    return probe_inputs


@pytest.fixture(scope="session")
def narx():
    """A fitted NARX model (lagged feedback: not exportable)."""
    from phantom_ctrl.learning import NARXRegressor

    rng = np.random.default_rng(3)
    U = rng.normal(size=(80, 2))
    return NARXRegressor(hidden=2, max_epochs=3, random_state=0).fit(U, np.sin(U[:, :1]))
