"""ESO specifics: discrete error poles, b0 = M̂⁻¹, measurement used."""

from __future__ import annotations

import numpy as np
import pytest

from phantom_ctrl.observers import ExtendedStateObserver, PositionExtendedStateObserver

CLASSES = [ExtendedStateObserver, PositionExtendedStateObserver]


@pytest.mark.parametrize("cls", CLASSES)
def test_error_poles_sit_at_beta(cls, sim):
    omega = np.array([149.0, 80.0, 300.0])
    obs = cls(sim.N, omega=omega)
    poles = np.linalg.eigvals(obs.error_matrix(1e-3))
    beta = np.exp(-omega * 1e-3)[:, None]
    # a repeated pole is ill-conditioned: the eigenvalues scatter by ~eps^(1/order)
    np.testing.assert_allclose(np.abs(poles - beta), 0, atol=1e-4)
    np.testing.assert_allclose(np.prod(poles, axis=1).real, beta[:, 0] ** poles.shape[1], rtol=1e-9)


@pytest.mark.parametrize(
    ("cls", "omega"), [(ExtendedStateObserver, 149.0), (PositionExtendedStateObserver, 188.0)]
)
def test_defaults_are_bandwidth_matched(cls, omega, sim):
    order = cls(sim.N).error_matrix(1e-3).shape[-1]
    np.testing.assert_allclose(cls(sim.N).omega, omega)
    assert abs(omega * np.sqrt(2 ** (1 / order) - 1) - 95.8) < 1.0  # −3 dB of (ω/(s+ω))^order


@pytest.mark.parametrize("cls", CLASSES)
def test_non_diagonal_inertia_is_decoupled_by_full_b0(cls, sim):
    # b0 = diag(1/M̂_ii) alone would leave ~7 % of M̂(M̂⁻¹ − diag) u0 in the estimate here; the
    # remaining error is the ESO's lag behind f = M̂(q)⁻¹ τ_dist, which varies with q.
    d = np.array([0.02, -0.01, 0.015])
    q0, amp = np.zeros((1, sim.N)), np.full((1, sim.N), 0.2)
    _, est = sim.simulate(
        cls(sim.N), sim.Plant(inertia_coupling=0.5), q0, amp * np.pi, lambda s: d, 300, amp
    )
    np.testing.assert_allclose(est[-1, 0], d, rtol=5e-3)


def test_position_eso_ignores_the_velocity_measurement(sim):
    from phantom_ctrl.model.terms import State

    plant, q, v = sim.Plant(), np.zeros((1, sim.N)), np.full((1, sim.N), 0.1)
    outs = []
    for noise in (0.0, 1.0):
        obs = PositionExtendedStateObserver(sim.N)
        obs.reset(State(0.0, q, v), plant.terms(q, v))
        v1 = v + noise
        outs.append(obs.update(State(1e-3, q + 1e-4, v1), q, plant.terms(q + 1e-4, v), 1e-3))
    np.testing.assert_array_equal(outs[0], outs[1])
