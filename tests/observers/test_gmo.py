"""GMO specifics: equivalence with the NDOB, discrete forms, Christoffel form."""

from __future__ import annotations

import numpy as np
import pytest

from phantom_ctrl.errors import ConfigError, GainError
from phantom_ctrl.model.terms import State
from phantom_ctrl.observers import GeneralizedMomentumObserver, NonlinearDisturbanceObserver

STEP = np.array([0.02, -0.01, 0.015])  # [N·m]


def _smooth_dist(s):
    w = 2 * np.pi
    return np.array([0.02 * np.sin(w * s), 0.01 * np.cos(3 * w * s), 0.015 * np.sin(2 * w * s + 1)])


def _moving(sim, dist, steps=400, coupling=0.0):
    """Two moving runs (one plant run, watched by every observer that needs it)."""
    q0, amp = np.zeros((2, sim.N)), np.array([[0.2, 0.3, 0.25], [0.3, 0.15, 0.2]])
    return sim.run_plant(sim.Plant(inertia_coupling=coupling), q0, amp * np.pi, dist, steps, amp)


def _run(sim, obs, dist, steps=400, coupling=0.0):
    run = _moving(sim, dist, steps, coupling)
    return run.t, sim.observe(obs, run)


@pytest.fixture(scope="module")
def smooth(sim):
    return _moving(sim, _smooth_dist)


@pytest.fixture(scope="module")
def smooth_coupled(sim):
    return _moving(sim, _smooth_dist, coupling=0.3)


def test_tracks_ndob_with_K_O_equal_L(sim, smooth):
    t, gmo = smooth.t, sim.observe(GeneralizedMomentumObserver(sim.N, K_O=95.8), smooth)
    ndob = sim.observe(NonlinearDisturbanceObserver(sim.N), smooth)
    diff = np.abs(gmo - ndob)
    assert np.max(diff) <= 0.02 * 0.02  # the initial step: Euler vs exact pole, < 2 %
    # smooth part: the Euler pole 1 − hL is ~5 % faster than e^{−hL}, a lag difference of
    # ~0.05·ω/L of the 3 Hz component's amplitude; allow 1 % of the largest amplitude
    assert np.max(diff[t > 0.1]) <= 0.01 * 0.02


def test_form_A_is_the_explicit_ndob_for_constant_M_hat(sim, smooth):
    gmo = sim.observe(GeneralizedMomentumObserver(sim.N, form="A"), smooth)
    ndob = sim.observe(NonlinearDisturbanceObserver(sim.N), smooth)
    np.testing.assert_allclose(gmo, ndob, rtol=0, atol=1e-12)


def test_form_B_step_is_the_exact_first_order_response(sim):
    t, est = _run(
        sim, GeneralizedMomentumObserver(sim.N, K_O=[95.8, 150.0, 60.0]), lambda s: STEP, 200
    )
    expected = STEP * (1 - np.exp(-np.outer(t, [95.8, 150.0, 60.0])))
    np.testing.assert_allclose(est, np.broadcast_to(expected[:, None], est.shape), atol=1e-8)


@pytest.mark.parametrize("form", ["A", "B"])
def test_christoffel_and_general_forms_agree_for_configuration_dependent_M(form, sim,
                                                                          smooth_coupled):
    runs = [sim.observe(GeneralizedMomentumObserver(sim.N, form=form, christoffel=c),
                        smooth_coupled) for c in (False, True)]
    assert np.max(np.abs(runs[0] - runs[1])) <= 1e-8
    # both are the discrete first-order filter of τ_dist, whatever M̂(q) does
    a = np.exp(-95.8e-3) if form == "B" else 1 - 95.8e-3
    ref = [np.zeros(sim.N)]
    for k in range(1, runs[0].shape[0]):
        ref.append(a * ref[-1] + (1 - a) * _smooth_dist((k - 0.5) * 1e-3))
    ref = np.array(ref)[:, None]
    assert np.max(np.abs(runs[1] - ref)) <= 1e-6


def test_christoffel_flag_without_C_uses_the_general_form(sim):
    q0 = np.zeros((1, sim.N))
    held = sim.run_plant(sim.Plant(), q0, q0, _smooth_dist, 50)
    runs = [sim.observe(GeneralizedMomentumObserver(sim.N, christoffel=c), held)
            for c in (False, True)]
    np.testing.assert_array_equal(runs[0], runs[1])


def test_form_A_stability_limit_and_bad_config(sim):
    plant, q = sim.Plant(), np.zeros((1, sim.N))
    obs = GeneralizedMomentumObserver(sim.N, K_O=2500.0, form="A")
    obs.reset(State(0.0, q, q), plant.terms(q, q))
    with pytest.raises(GainError, match="K_O"):
        obs.update(State(1e-3, q, q), q, plant.terms(q, q), 1e-3)
    with pytest.raises(ConfigError, match="form"):
        GeneralizedMomentumObserver(sim.N, form="C")
    with pytest.raises(GainError, match="diagonal"):
        GeneralizedMomentumObserver(sim.N, K_O=np.full((3, 3), 95.8))
