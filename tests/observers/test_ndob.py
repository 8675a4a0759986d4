"""NDOB specifics: Eq. (7) step response, discretisation, gains."""

from __future__ import annotations

import numpy as np
import pytest

from phantom_ctrl.errors import ConfigError, GainError
from phantom_ctrl.model.terms import State
from phantom_ctrl.observers import NonlinearDisturbanceObserver

STEP = np.array([0.02, -0.01, 0.015])  # [N·m]
L = 0.0958 / 1e-3  # Table I: Y / M̂ [1/s]


def _step_response(sim, **kw):
    q0 = np.zeros((1, sim.N))
    amp = np.full((1, sim.N), 0.25)
    v0 = amp * np.pi
    obs = NonlinearDisturbanceObserver(sim.N, **kw)
    t, est = sim.simulate(obs, sim.Plant(), q0, v0, lambda s: STEP, 150, amp)
    return t, est[:, 0] / STEP


@pytest.mark.parametrize("method", ["explicit", "implicit"])
def test_step_response_is_first_order_with_pole_L(method, sim):
    t, y = _step_response(sim, method=method)
    assert np.max(np.abs(y - (1 - np.exp(-L * t))[:, None])) <= 0.02


@pytest.mark.parametrize(
    ("method", "pole"), [("explicit", 1 - L * 1e-3), ("implicit", 1 / (1 + L * 1e-3))]
)
def test_discrete_pole_is_that_of_the_euler_rule(method, pole, sim):
    t, y = _step_response(sim, method=method)
    k = np.arange(len(t))[:, None]
    np.testing.assert_allclose(y, np.broadcast_to(1 - pole**k, y.shape), rtol=0, atol=1e-6)


def test_estimate_starts_at_zero_with_z0_minus_Y_qdot(sim):
    t, y = _step_response(sim)
    assert y[0].tolist() == [0.0, 0.0, 0.0]
    assert 0 < y[1, 0] < 0.2  # causal: one period of filtering, not a jump


def test_constant_M_hat_equals_terms_M(sim):
    q0, amp = np.zeros((2, sim.N)), np.full((2, sim.N), 0.2)
    runs = []
    for kw in ({}, {"M_hat": 1e-3}):
        obs = NonlinearDisturbanceObserver(sim.N, **kw)
        runs.append(sim.simulate(obs, sim.Plant(), q0, amp * np.pi, lambda s: STEP, 50, amp)[1])
    np.testing.assert_allclose(runs[0], runs[1], rtol=0, atol=1e-14)


def test_full_Y_matrix_converges(sim):
    Y = 0.0958 * np.array([[1.0, 0.2, 0.0], [-0.2, 1.0, 0.1], [0.0, 0.0, 1.2]])
    q0 = np.zeros((1, sim.N))
    obs = NonlinearDisturbanceObserver(sim.N, Y=Y, method="implicit")
    _, est = sim.simulate(obs, sim.Plant(), q0, q0, lambda s: STEP, 200)
    np.testing.assert_allclose(est[-1, 0], STEP, rtol=1e-4)


def test_explicit_unstable_gain_detected_at_first_update(sim):
    plant, q = sim.Plant(), np.zeros((1, sim.N))
    obs = NonlinearDisturbanceObserver(sim.N, Y=2.5, M_hat=1e-3)
    obs.reset(State(0.0, q, q), plant.terms(q, q))
    obs.update(State(1e-4, q, q), q, plant.terms(q, q), 1e-4)  # L·dt = 0.25: fine
    with pytest.raises(GainError, match="Y"):
        obs.update(State(1e-3, q, q), q, plant.terms(q, q), 1e-3)  # L·dt = 2.5
    stiff = NonlinearDisturbanceObserver(sim.N, Y=2.5, M_hat=1e-3, method="implicit")
    _, est = sim.simulate(stiff, plant, q, q, lambda s: STEP, 20)
    np.testing.assert_allclose(est[-1, 0], STEP, rtol=1e-6)


def test_invalid_configuration_raises(sim):
    with pytest.raises(ConfigError, match="method"):
        NonlinearDisturbanceObserver(sim.N, method="rk4")
    with pytest.raises(GainError, match="M_hat"):
        asymmetric = np.array([[1e-3, 1e-4, 0], [0, 1e-3, 0], [0, 0, 1e-3]])
        NonlinearDisturbanceObserver(sim.N, M_hat=asymmetric)
    with pytest.raises(GainError, match="Y"):
        NonlinearDisturbanceObserver(sim.N, Y=np.array([[1.0, 3.0, 0], [-3.0, -1.0, 0], [0, 0, 1]]))
