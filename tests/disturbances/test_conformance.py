"""Every end-effector force disturbance maps its force through Jᵀ and honours the protocol."""

import numpy as np
import pytest

from phantom_ctrl.disturbances import (
    Box,
    Disturbance,
    FourierForce,
    HalfSpace,
    HumanForce,
    JointTorque,
    PayloadWeight,
)

FORCE_DISTURBANCES = {
    "payload": lambda: PayloadWeight(),
    "fourier": lambda: FourierForce(scale=3.0),
    "halfspace": lambda: HalfSpace([0.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
    "box": lambda: Box([-5.0, -5.0, -5.0], [5.0, 0.5, 5.0]),
    "human": lambda: HumanForce.ramp_hold_release([1.0, 1.0, 0.0], 2.0, 0.0, 0.5, 1.0, 0.5),
}


@pytest.mark.parametrize("name", sorted(FORCE_DISTURBANCES))
@pytest.mark.parametrize("n", [3, 5])
def test_tau_is_jacobian_transpose_force(name, n, make_terms):
    dist = FORCE_DISTURBANCES[name]()
    B = 6
    x = np.column_stack([np.zeros(B), -np.linspace(0.01, 0.2, B), np.zeros(B)])
    terms = make_terms(B=B, n=n, x=x)
    eff = dist.apply(0.7, np.zeros((B, n)), np.zeros((B, n)), terms)
    assert eff.tau.shape == (B, n) and eff.force_task.shape == (B, 3)
    assert np.any(eff.force_task != 0.0)
    np.testing.assert_allclose(
        eff.tau, np.einsum("bjn,bj->bn", terms.J, eff.force_task), rtol=1e-12, atol=1e-15
    )
    assert dist.external


@pytest.mark.parametrize("name", sorted(FORCE_DISTURBANCES) + ["joint_torque"])
def test_protocol_and_reset_is_harmless(name, make_terms):
    dist = FORCE_DISTURBANCES.get(name, lambda: JointTorque(np.ones(3)))()
    assert isinstance(dist, Disturbance)
    terms = make_terms(B=2)
    q = np.zeros((2, 3))
    before = dist.apply(1.0, q, q, terms).tau.copy()
    dist.reset(np.random.default_rng(0))
    np.testing.assert_array_equal(dist.apply(1.0, q, q, terms).tau, before)
