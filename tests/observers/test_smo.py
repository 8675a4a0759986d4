"""SMO specifics: discrete linear recursion, bandwidth design, sliding terms, stability, gains."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import lfilter

from phantom_ctrl.errors import GainError
from phantom_ctrl.model.terms import State
from phantom_ctrl.observers import GeneralizedMomentumObserver, SlidingModeMomentumObserver
from phantom_ctrl.observers.smo import linear_gains, minus_3db_bandwidth

STEP = np.array([0.02, -0.01, 0.015])  # [N·m]
H = 1e-3  # [s]
K1_CRIT, K2_CRIT = linear_gains(95.8, 1.0)  # critically damped, ω = 38.59 rad/s


def _held_run(sim, dist, steps):
    """The plant held at q = 0 under τ_dist (one run, watched by every observer needing it)."""
    q0 = np.zeros((1, sim.N))
    return sim.run_plant(sim.Plant(), q0, q0, dist, steps)


@pytest.fixture(scope="module")
def held_step(sim):
    """900 periods held under the step STEP (the first 600 are a 600-period run)."""
    return _held_run(sim, lambda s: STEP, 900)


def _moving(sim, obs, dist, steps, coupling=0.0):
    q0, amp = np.zeros((2, sim.N)), np.array([[0.2, 0.3, 0.25], [0.3, 0.15, 0.2]])
    return sim.simulate(
        obs, sim.Plant(inertia_coupling=coupling), q0, amp * np.pi, dist, steps, amp
    )


def _settling_time(t, err, tol):
    """First time after which |err| stays <= tol (inf if it never does)."""
    above = np.nonzero(err > tol)[0]
    if not above.size:
        return 0.0
    return t[above[-1] + 1] if above[-1] + 1 < len(t) else np.inf


def test_default_gains_are_bandwidth_matched_and_overdamped(sim):
    obs = SlidingModeMomentumObserver(sim.N)
    assert obs.DEFAULT_DAMPING == 6.0
    np.testing.assert_allclose(
        (obs.K1[0], obs.K2[0]), linear_gains(95.8, obs.DEFAULT_DAMPING), rtol=1e-4
    )
    np.testing.assert_allclose(minus_3db_bandwidth(obs.K1, obs.K2), 95.8, rtol=1e-4)
    assert np.all(obs.S1 == 0.0) and np.all(obs.S2 == 0.0)
    # the closed-form bandwidth is where |(K1 s + K2)/(s² + K1 s + K2)| = 1/√2
    for z in (0.5, 1.0, 6.0):
        k1, k2 = linear_gains(95.8, z)
        s = 1j * minus_3db_bandwidth(k1, k2)
        assert abs(abs((k1 * s + k2) / (s * s + k1 * s + k2)) - 2**-0.5) < 1e-12
        assert abs(k1 - 2 * z * np.sqrt(k2)) < 1e-9  # K1 = 2ξω_n, K2 = ω_n²
    np.testing.assert_allclose(np.sqrt(K2_CRIT), 95.8 / np.sqrt(3 + np.sqrt(10)), rtol=1e-12)


@pytest.mark.parametrize("coupling", [0.0, 0.3])
def test_linear_step_response_is_the_discrete_second_order_recursion(coupling, sim):
    # r/x = [hK1 + (h²K2 − hK1) z⁻¹] / [1 − (2 − hK1) z⁻¹ + (1 − hK1 + h²K2) z⁻²], per joint
    K1 = np.array([K1_CRIT, 95.14, 30.0])
    K2 = np.array([K2_CRIT, 62.86, 900.0])
    obs = SlidingModeMomentumObserver(sim.N, K1=K1, K2=K2)
    t, est = _moving(sim, obs, lambda s: STEP, 400, coupling)
    for j in range(sim.N):
        num = [H * K1[j], H * H * K2[j] - H * K1[j]]
        den = [1.0, -(2.0 - H * K1[j]), 1.0 - H * K1[j] + H * H * K2[j]]
        ref = np.concatenate([[0.0], lfilter(num, den, np.full(len(t) - 1, STEP[j]))])
        np.testing.assert_allclose(
            est[:, :, j], np.broadcast_to(ref[:, None], (len(t), 2)), rtol=0, atol=2e-8
        )


def test_critically_damped_step_overshoots_by_exp_minus_two_and_settles_exactly(sim, held_step):
    # the zero at −K2/K1 = −ω/2: r/D = 1 − (1 − ωt) e^{−ωt}, peak 1 + e⁻² at ωt = 2
    obs = SlidingModeMomentumObserver(sim.N, K1=K1_CRIT, K2=K2_CRIT)
    run = held_step.head(600)
    t, est = run.t, sim.observe(obs, run)
    y = est[:, 0] / STEP
    omega = np.sqrt(K2_CRIT)
    cont = 1 - (1 - omega * t) * np.exp(-omega * t)
    assert np.max(np.abs(y - cont[:, None])) <= 0.02  # explicit Euler at ωh = 0.039
    np.testing.assert_allclose(y.max(axis=0) - 1, np.exp(-2), atol=0.01)
    np.testing.assert_allclose(t[np.argmax(y, axis=0)], 2 / omega, atol=2 * H)
    np.testing.assert_allclose(est[-1, 0], STEP, rtol=1e-6)  # integral action: exact


def test_ramp_is_tracked_without_lag_unlike_the_gmo(sim):
    # e/τ_dist = s²/(s² + K1 s + K2): type 2, a ramp leaves no steady-state lag, whereas the
    # GMO's first-order filter lags by 1/K_O. Discretely σ → 0 means P̂_{k-1} → P_k, so
    # τ̂_k = (P̂_k − P̂_{k-1})/h → x_{k+1}, the average of τ_dist over [t_k, t_k + h]:
    # the estimate leads τ_dist(t_k) by exactly h/2.
    rate = np.array([0.1, -0.05, 0.08])  # [N·m/s]
    smo = SlidingModeMomentumObserver(sim.N, K1=K1_CRIT, K2=K2_CRIT)
    run = _held_run(sim, lambda s: rate * s, 800)
    t, est = run.t, sim.observe(smo, run)
    gmo = sim.observe(GeneralizedMomentumObserver(sim.N, K_O=95.8), run)
    late = t >= 0.6
    lead = np.outer(t[late] + H / 2, rate)
    assert np.max(np.abs(est[late, 0] - lead)) <= 1e-6 * np.max(np.abs(rate))
    lag = (np.outer(t[late], rate) - gmo[late, 0]) / rate  # [s]
    np.testing.assert_allclose(lag, 1 / 95.8, rtol=0.01)


def test_sliding_terms_converge_in_finite_time_where_the_linear_part_is_slow(sim, held_step):
    # same K1, K2 (critically damped at ω = 10 rad/s, error (1 − ωt) e^{−ωt}, 2 % after
    # ~0.54 s); the super-twisting terms drive σ to zero in finite time, after which only
    # the discrete chatter of order S2·h is left
    K1, K2, S1, S2 = 20.0, 100.0, 0.5, 0.1
    t, lin = held_step.t, sim.observe(SlidingModeMomentumObserver(sim.N, K1=K1, K2=K2), held_step)
    stw_obs = SlidingModeMomentumObserver(sim.N, K1=K1, K2=K2, S1=S1, S2=S2)
    stw = sim.observe(stw_obs, held_step)
    e_lin, e_stw = (np.abs(e[:, 0] - STEP) for e in (lin, stw))
    final = t >= 0.3
    assert np.max(e_stw[final]) <= 1.5 * S2 * H  # the discrete sliding-mode accuracy
    assert np.all(np.max(e_stw[final], axis=0) <= 0.2 * np.max(e_lin[final], axis=0))
    for j in range(sim.N):
        tol = 0.02 * abs(STEP[j])
        t_lin, t_stw = _settling_time(t, e_lin[:, j], tol), _settling_time(t, e_stw[:, j], tol)
        assert 0.5 < t_lin < t[-1]  # the linear part does settle, slowly
        assert t_stw < 0.4 * t_lin, (j, t_stw, t_lin)


def test_discrete_error_map_and_its_stability_bound(sim):
    obs = SlidingModeMomentumObserver(sim.N, K1=[K1_CRIT, 95.14, 30.0], K2=[K2_CRIT, 62.86, 900.0])
    A, b, c, d = obs.discrete_model(H)
    for j in range(sim.N):
        k1, k2 = obs.K1[j], obs.K2[j]
        poly = np.poly(A[j])
        np.testing.assert_allclose(poly, [1, -(2 - H * k1), 1 - H * k1 + H * H * k2], atol=1e-14)
        # DC gain of r/x is one: c (I − A)⁻¹ b + d
        np.testing.assert_allclose(c[j] @ np.linalg.solve(np.eye(2) - A[j], b[j]) + d[j], 1.0)
    # critical damping has a double pole at 1 − hK1/2
    np.testing.assert_allclose(np.linalg.eigvals(A[0]), 1 - H * K1_CRIT / 2, atol=1e-6)
    # stable iff hK2 < K1 < 2/h + hK2/2
    k2 = 4.0e5
    upper = 2 / H + H * k2 / 2
    SlidingModeMomentumObserver(sim.N, K1=0.999 * upper, K2=k2).discrete_model(H)
    with pytest.raises(GainError, match="K1"):
        SlidingModeMomentumObserver(sim.N, K1=1.001 * upper, K2=k2).discrete_model(H)
    SlidingModeMomentumObserver(sim.N, K1=1.001 * H * k2, K2=k2).discrete_model(H)
    with pytest.raises(GainError, match="K2"):
        SlidingModeMomentumObserver(sim.N, K1=0.999 * H * k2, K2=k2).discrete_model(H)


def test_unstable_K1_dt_detected_at_first_update(sim):
    plant, q = sim.Plant(), np.zeros((1, sim.N))
    obs = SlidingModeMomentumObserver(sim.N, K1=[95.14, 2500.0, 95.14])
    obs.reset(State(0.0, q, q), plant.terms(q, q))
    obs.update(State(1e-4, q, q), q, plant.terms(q, q), 1e-4)  # K1·dt = 0.25: fine
    with pytest.raises(GainError, match=r"K1.*joint 1"):
        obs.update(State(1e-3, q, q), q, plant.terms(q, q), 1e-3)  # K1·dt = 2.5


@pytest.mark.parametrize(
    ("params", "match"),
    [
        ({"K1": np.ones(4)}, "K1 must be a scalar"),
        ({"K2": np.ones((2, 2))}, "K2 must be a scalar"),
        ({"K1": -95.14}, "K1 must be > 0"),
        ({"K2": [62.86, 0.0, 62.86]}, "K2 must be > 0"),
        ({"S1": -0.1}, "S1 must be >= 0"),
        ({"S2": [0.1, -0.1, 0.1]}, "S2 must be >= 0"),
        ({"S2": np.full((3, 3), 0.1)}, "S2 must be diagonal"),
        ({"S1": np.nan}, "S1 contains NaN"),
    ],
    ids=str,
)
def test_bad_gains_raise_gain_error(params, match, sim):
    with pytest.raises(GainError, match=match):
        SlidingModeMomentumObserver(sim.N, **params)


def test_zero_sliding_gains_allowed_and_per_joint_gains_accepted(sim):
    obs = SlidingModeMomentumObserver(sim.N, K1=np.diag([90.0, 95.0, 100.0]), S1=[0.0, 0.1, 0.2])
    np.testing.assert_array_equal(obs.K1, [90.0, 95.0, 100.0])
    np.testing.assert_array_equal(obs.S1, [0.0, 0.1, 0.2])
    with pytest.raises(GainError, match="bandwidth and damping"):
        linear_gains(95.8, 0.0)
