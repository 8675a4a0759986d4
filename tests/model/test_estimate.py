"""The estimate ("hat") model: paper scaling, seeded perturbation, M̂ validation."""

from __future__ import annotations

import numpy as np
import pytest

from phantom_ctrl.errors import GainError
from phantom_ctrl.model.estimate import EstimateModel


@pytest.fixture(scope="module")
def phantom():
    from phantom_ctrl.model.loading import load_phantom

    return load_phantom()


@pytest.fixture(scope="module")
def states():
    rng = np.random.default_rng(3)
    return rng.uniform([-0.5, -0.3, 0.2], [0.5, 0.5, 0.9], (5, 3)), rng.uniform(-1, 1, (5, 3))


def test_zero_error_gives_the_true_terms(phantom, states):
    q, v = states
    true = phantom.terms(q, v)
    est = EstimateModel.scaled(3, model_error=0.0, mass_matrix=None).terms(q, v, true)
    np.testing.assert_array_equal(est.Cv, true.Cv)
    np.testing.assert_array_equal(est.g, true.g)
    np.testing.assert_array_equal(est.M, true.M)
    np.testing.assert_allclose(est.Cv, phantom.nonlinear_effects(q, v) - phantom.gravity(q),
                               atol=1e-12)
    assert est.J is true.J and est.x is true.x  # kinematics are the true robot's


def test_error_level_scales_coriolis_and_gravity(phantom, states):
    q, v = states
    true = phantom.terms(q, v)
    for e in (0.1, 0.5):
        est = EstimateModel.scaled(3, model_error=e).terms(q, v, true)
        np.testing.assert_allclose(est.Cv, (1 - e) * true.Cv, rtol=1e-15)
        np.testing.assert_allclose(est.g, (1 - e) * true.g, rtol=1e-15)
        np.testing.assert_array_equal(est.M, np.broadcast_to(1e-3 * np.eye(3), (5, 3, 3)))
    full = EstimateModel.scaled(3, model_error=1.0).terms(q, v, true)
    assert np.all(full.Cv == 0.0) and np.all(full.g == 0.0)


def test_terms_are_read_only(phantom, states):
    q, v = states
    est = EstimateModel.scaled(3, 0.1).terms(q, v, phantom.terms(q, v))
    for a in (est.M, est.Cv, est.g):
        with pytest.raises(ValueError):
            a[0, 0] = 1.0


def test_perturbation_is_seeded(phantom, states):
    q, v = states
    true = phantom.terms(q, v)

    def g_of(seed):
        return EstimateModel.perturbed(phantom, 0.1, seed).terms(q, v, true).g

    np.testing.assert_array_equal(g_of(7), g_of(7))
    assert not np.allclose(g_of(7), g_of(8))
    est = EstimateModel.perturbed(phantom, 0.1, 7).robot
    ratio = np.array([est.pin_model.inertias[j].mass / phantom.pin_model.inertias[j].mass
                      for j in range(1, phantom.pin_model.njoints)
                      if phantom.pin_model.inertias[j].mass > 0])
    assert np.all((0.9 <= ratio) & (ratio <= 1.1)) and np.ptp(ratio) > 0


def test_zero_spread_perturbation_is_the_true_robot(phantom, states):
    q, v = states
    true = phantom.terms(q, v)
    est = EstimateModel.perturbed(phantom, 0.0, 1).terms(q, v, true)
    np.testing.assert_allclose(est.g, true.g, atol=1e-12)
    np.testing.assert_allclose(est.M, true.M, atol=1e-12)


@pytest.mark.parametrize(
    "M_hat",
    [np.ones(3), np.ones((2, 3)), [[1.0, 0.5], [0.0, 1.0]], -np.eye(3), np.zeros((3, 3))],
    ids=["vector", "non-square", "non-symmetric", "negative", "singular"],
)
def test_invalid_mass_matrix_raises(M_hat):
    with pytest.raises(GainError, match="M_hat"):
        EstimateModel(M_hat=np.asarray(M_hat, dtype=float))


@pytest.mark.parametrize("e", [-0.1, 1.5])
def test_model_error_out_of_range_raises(e):
    with pytest.raises(GainError, match="model_error"):
        EstimateModel.scaled(3, model_error=e)
    with pytest.raises(GainError, match="spread"):
        EstimateModel.perturbed(None, 1.0, 0)  # type: ignore[arg-type]


def test_mass_matrix_is_a_read_only_copy():
    M = 2e-3 * np.eye(3)
    est = EstimateModel(M_hat=M)
    M[0, 0] = 5.0
    assert est.M_hat[0, 0] == 2e-3
    with pytest.raises(ValueError):
        est.M_hat[0, 0] = 1.0
