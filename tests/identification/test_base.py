import numpy as np

from identification import FrictionTerms, Regressor, base_parameters
from identification.base import random_states


def test_phantom_has_the_eight_inertial_combinations_of_section_4_3(phantom_base, phantom_reg):
    # docs/phantom-model.md §4.3: A0, A2, A3, K, M22, M33, kg2, kg3 -> 8, plus 3 viscous + 3 Coulomb
    assert phantom_base.n_inertial == 8
    assert phantom_base.count == 8 + 2 * phantom_reg.nv
    assert phantom_base.K_b.shape == (phantom_base.count, phantom_reg.n_params)


def test_full_parameter_set_has_more_base_parameters_than_the_symmetric_one(phantom):
    reg = Regressor(phantom, FrictionTerms(), inertial="full")
    base = base_parameters(reg)
    assert base.n_inertial > 8  # products of inertia and lateral COMs become identifiable
    assert base.count == base.n_inertial + 6


def test_base_regressor_reproduces_every_standard_parameter_vector(phantom_reg, phantom_base):
    rng = np.random.default_rng(7)
    q, v, a = random_states(phantom_reg, 50, seed=11)  # states not used by the QR
    W = phantom_reg.matrix(q, v, a)
    for _ in range(3):
        pi = rng.standard_normal(phantom_reg.n_params)
        lhs = np.einsum("knp,p->kn", W, pi)
        rhs = np.einsum("knb,b->kn", phantom_base.project(W), phantom_base.from_standard(pi))
        np.testing.assert_allclose(lhs, rhs, atol=1e-10 * np.abs(lhs).max())


def test_base_parameters_are_deterministic_and_pivots_are_identity(phantom_reg):
    b1, b2 = base_parameters(phantom_reg, seed=5), base_parameters(phantom_reg, seed=5)
    np.testing.assert_array_equal(b1.K_b, b2.K_b)
    np.testing.assert_array_equal(b1.K_b[:, b1.independent], np.eye(b1.count))
    assert not b1.K_b.flags.writeable


def test_ur5_rank_is_computed(ur5):
    reg = Regressor(ur5, FrictionTerms(), inertial="full")
    base = base_parameters(reg)
    assert 0 < base.n_inertial < reg.n_inertial
    assert base.count == base.n_inertial + 12
