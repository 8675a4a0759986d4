"""Std calibration and the out-of-domain report on separated logs."""

import numpy as np
import pytest
from sklearn.linear_model import LinearRegression

from phantom_ctrl.io.log import RunLog, read_log
from phantom_ctrl.learning import BayesianMLPRegressor
from phantom_ctrl.learning.separation import attach_separation
from phantom_ctrl.learning.uncertainty import (
    OOD_WARN_FRACTION,
    UncertaintyMetrics,
    ood_line,
    score_uncertainty,
)


def _log(K, seed, scale=1.0):
    """A RunLog whose observer sees τ_ext + τ_int(x, ẋ) + noise, τ_int a smooth function."""
    rng = np.random.default_rng(seed)
    x = scale * rng.uniform(-0.05, 0.05, size=(K, 1, 3))
    xd = scale * rng.uniform(-0.1, 0.1, size=(K, 1, 3))
    tau_int = np.tanh(20 * x) * 0.01 + 0.02 * xd
    tau_ext = 0.01 * np.sin(np.arange(K) / 20.0)[:, None, None] * np.ones((1, 1, 3))
    obs = tau_ext + tau_int + 1e-3 * rng.standard_normal((K, 1, 3))
    q = rng.uniform(-0.5, 0.5, size=(K, 1, 3))  # a log has joint states (read_log needs them)
    sig = {"q": q, "v": np.zeros_like(q), "x": x, "xdot": xd, "tau_ext": tau_ext,
           "tau_int": tau_int, "tau_hat_ndob": obs}
    return RunLog(np.arange(K) * 0.01, sig)


@pytest.fixture(scope="module")
def model():
    train = _log(3000, seed=0)
    X = np.concatenate([train["x"], train["xdot"]], axis=2)[:, 0]
    y = (train["tau_hat_ndob"] - train["tau_ext"])[:, 0]  # free-motion targets: τ_int + noise
    return BayesianMLPRegressor(6, max_epochs=150, validation_fraction=0.2,
                                random_state=0).fit(X, y)


def test_separated_log_carries_std_and_ood_flags_through_parquet(model, tmp_path):
    log = attach_separation(_log(400, seed=1), model)
    assert log["tau_nn_std"].shape == log["tau_nn"].shape
    assert set(np.unique(log["nn_ood"])) <= {0.0, 1.0}
    back = read_log(log.to_parquet(tmp_path / "log.parquet"))
    np.testing.assert_array_equal(back["tau_nn_std"], log["tau_nn_std"])
    assert "nn_ood_3" in log.columns() and "tau_nn_std_1" in log.columns()
    plain = LinearRegression().fit(np.zeros((4, 6)), np.zeros((4, 3)))
    assert "tau_nn_std" not in attach_separation(_log(50, seed=1), plain).signals


def test_in_domain_coverage_is_gaussian_and_out_of_domain_warns(model):
    inside = score_uncertainty(attach_separation(_log(4000, seed=2), model))
    assert np.all((inside.coverage_1sigma > 0.6) & (inside.coverage_1sigma < 0.76))
    assert np.all((inside.coverage_2sigma > 0.92) & (inside.coverage_2sigma < 0.98))
    assert inside.ood_fraction <= OOD_WARN_FRACTION
    assert not ood_line("in", inside).startswith("warning:")
    outside = score_uncertainty(attach_separation(_log(400, seed=3, scale=3.0), model))
    assert outside.ood_fraction > OOD_WARN_FRACTION
    assert np.all(outside.mean_std_Nm > inside.mean_std_Nm)
    assert ood_line("fast", outside).startswith("warning: fast:")


def test_no_std_no_score():
    assert score_uncertainty(_log(10, seed=4)) is None
    m = UncertaintyMetrics(np.ones(3), np.ones(3), np.ones(3), 0.5)
    assert m.as_dict()["ood_fraction"] == 0.5
