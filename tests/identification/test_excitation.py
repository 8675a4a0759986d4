import numpy as np
import pytest

from identification import ExcitationProblem, design_excitation
from phantom_ctrl.errors import ConfigError


@pytest.fixture(scope="module")
def problem(phantom_reg, phantom_base):
    return ExcitationProblem(phantom_reg, phantom_base, v_max=2.0, a_max=10.0, base_frequency=0.2)


@pytest.fixture(scope="module")
def design(problem):
    # L-BFGS-B stops at the same point (condition number 42.58, best draw 43.18) after 3
    # iterations as after 15
    return design_excitation(problem, n_random=20, n_restarts=1, maxiter=3, seed=0)


def test_optimised_excitation_beats_the_median_random_trajectory(design):
    assert design.condition_number < design.random_median
    assert design.random_condition_numbers.size == 20
    assert not design.random_condition_numbers.flags.writeable


def test_every_candidate_respects_actuated_and_tree_limits(problem, phantom):
    rng = np.random.default_rng(3)
    m = phantom.pin_model
    t = np.linspace(0.0, 5.0, 1001)
    for _ in range(5):
        ref = problem.trajectory(rng.uniform(-1, 1, problem.size)).sample(t)
        q, v, a = ref.pos[:, 0], ref.vel[:, 0], ref.acc[:, 0]
        assert np.all(q >= phantom.q_lower) and np.all(q <= phantom.q_upper)
        assert np.abs(v).max() <= 2.0 and np.abs(a).max() <= 10.0
        q_tree = q @ np.asarray(phantom.G).T
        assert np.all(q_tree >= m.lowerPositionLimit - 1e-3)
        assert np.all(q_tree <= m.upperPositionLimit + 1e-3)
        np.testing.assert_allclose(v[0], 0.0, atol=1e-12)  # rest-to-rest start


def test_design_is_deterministic_for_a_seed(problem):
    d1 = design_excitation(problem, n_random=4, n_restarts=0, seed=9)
    d2 = design_excitation(problem, n_random=4, n_restarts=0, seed=9)
    np.testing.assert_array_equal(d1.trajectory.coefficients[0], d2.trajectory.coefficients[0])


def test_logdet_criterion_and_bad_arguments(phantom_reg, phantom_base):
    p = ExcitationProblem(phantom_reg, phantom_base, 2.0, 10.0, criterion="logdet")
    d = design_excitation(p, n_random=3, n_restarts=0, seed=1)
    assert np.isfinite(d.condition_number)
    with pytest.raises(ConfigError):
        ExcitationProblem(phantom_reg, phantom_base, 2.0, 10.0, criterion="aopt")
    with pytest.raises(ConfigError):
        design_excitation(p, n_random=2, n_restarts=3)
