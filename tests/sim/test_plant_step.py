"""The plant's step and ground truth (phantom_ctrl.sim.core.plant_step) against NumPy, random
states."""

import numpy as np
import pytest

from phantom_ctrl.sim.core.plant_step import (
    ModelTerms,
    acceleration_batch,
    force_from_torque_batch,
    internal_truth_batch,
    payload_torque_batch,
    semi_implicit_euler_batch,
)


def _spd(rng, B, n):
    A = rng.normal(size=(B, n, n))
    return A @ A.transpose(0, 2, 1) + n * np.eye(n)


@pytest.mark.parametrize("n", [1, 2, 3, 6, 7])
def test_acceleration_satisfies_the_equation_of_motion(n):
    rng = np.random.default_rng(n)
    B = 4
    M = _spd(rng, B, n)
    Cv, g, tau, ext, internal, fric = rng.normal(size=(6, B, n))
    qdd = acceleration_batch(ModelTerms(M, Cv, g), tau, ext, internal, fric)
    lhs = np.einsum("bij,bj->bi", M, qdd) + Cv + g + fric
    np.testing.assert_allclose(lhs, tau + ext + internal, rtol=1e-12, atol=1e-12)


def test_semi_implicit_euler_uses_the_new_velocity_and_leaves_its_inputs():
    rng = np.random.default_rng(1)
    q, v, qdd = rng.normal(size=(3, 2, 4))
    q0, v0 = q.copy(), v.copy()
    q1, v1 = semi_implicit_euler_batch(q, v, qdd, 1e-3)
    np.testing.assert_array_equal(v1, v0 + 1e-3 * qdd)
    np.testing.assert_array_equal(q1, q0 + 1e-3 * v1)
    np.testing.assert_array_equal(q, q0)


def test_internal_truth_vanishes_for_an_exact_estimate_and_no_friction():
    rng = np.random.default_rng(2)
    B, n = 3, 4
    M = _spd(rng, B, n)
    Cv, g, tau, qdd = rng.normal(size=(4, B, n))
    zero = np.zeros((B, n))
    np.testing.assert_array_equal(
        internal_truth_batch(zero, tau, tau, zero, qdd, ModelTerms(M, Cv, g),
                             ModelTerms(M, Cv, g)), zero)
    # a 10 % error in S and g and a constant M̂: τ_int = −[ΔM q̈ + 0.1 C q̇ + 0.1 g]
    Mh = np.broadcast_to(np.eye(n), (B, n, n)).copy()
    got = internal_truth_batch(zero, tau, tau, zero, qdd, ModelTerms(M, Cv, g),
                               ModelTerms(Mh, 0.9 * Cv, 0.9 * g))
    want = -(np.einsum("bij,bj->bi", M - Mh, qdd) + 0.1 * Cv + 0.1 * g)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-14)


def test_payload_torque_is_the_dynamics_difference():
    rng = np.random.default_rng(3)
    B, n = 2, 3
    M, Mn = _spd(rng, B, n), _spd(rng, B, n)
    qdd, Cv, Cvn, g, gn = rng.normal(size=(5, B, n))
    want = -(np.einsum("bij,bj->bi", M - Mn, qdd) + (Cv - Cvn) + (g - gn))
    got = payload_torque_batch(ModelTerms(M, Cv, g), ModelTerms(Mn, Cvn, gn), qdd)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("n", [1, 2, 3, 6, 7])
def test_force_from_torque_is_the_least_squares_or_minimum_norm_solution(n):
    rng = np.random.default_rng(10 + n)
    B = 3
    J = rng.normal(size=(B, 3, n))
    tau = rng.normal(size=(B, n))
    F = force_from_torque_batch(J, tau)
    for b in range(B):  # lstsq: exact for n = 3, least squares n > 3, minimum norm n < 3
        want = np.linalg.lstsq(J[b].T, tau[b], rcond=None)[0]
        np.testing.assert_allclose(F[b], want, rtol=1e-9, atol=1e-12)
