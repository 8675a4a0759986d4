import numpy as np
import pytest

from identification import (
    Conditioning,
    FrictionTerms,
    Regressor,
    base_parameters,
    condition,
    identify,
    least_squares,
    simulate_data,
)
from identification.phantom import CAVUSOGLU, phantom_combinations
from phantom_ctrl.errors import ConfigError
from phantom_ctrl.model.identified import with_parameters
from phantom_ctrl.trajectories import ExcitingTrajectory


def _rel(a, b):
    return np.abs(a - b) / np.abs(b)


def test_noise_free_phantom_recovers_base_and_friction(
    phantom, phantom_reg, phantom_base, phantom_friction, helpers
):
    t, q, v, a = helpers.sample(helpers.trajectory(), 10.0, rate=200.0)
    data = simulate_data(phantom, q, v, a, t, phantom_friction.torque)
    est = identify(phantom_reg, phantom_base, data)
    true = helpers.true_beta(phantom_reg, phantom_base, phantom_friction)
    fric = np.array([n.startswith(("viscous", "coulomb")) for n in phantom_base.names])
    assert np.all(_rel(est.beta[~fric], true[~fric]) <= 1e-3)
    assert np.all(_rel(est.beta[fric], true[fric]) <= 1e-2)


def test_noisy_phantom_stays_within_five_percent(
    phantom, phantom_reg, phantom_base, phantom_friction, helpers
):
    t, q, v, a = helpers.sample(helpers.trajectory(), 20.0)
    raw = simulate_data(phantom, q, v, a, t, phantom_friction.torque, 1e-4, 1e-3, seed=2)
    assert raw.v is None  # only θ and τ are measured
    data = condition(raw, cutoff=10.0)
    est = identify(phantom_reg, phantom_base, data, "wls", Conditioning(10.0, trim=0.5, decimate=5))
    true = helpers.true_beta(phantom_reg, phantom_base, phantom_friction)
    assert np.all(_rel(est.beta, true) <= 0.05)
    assert np.all(est.std_error > 0)


def test_identified_combinations_reproduce_section_4_3(phantom, phantom_reg, phantom_base, helpers):
    t, q, v, a = helpers.sample(helpers.trajectory(seed=4), 10.0, rate=200.0)
    est = identify(phantom_reg, phantom_base, simulate_data(phantom, q, v, a, t))
    ref = np.asarray(phantom_reg.reference)
    pi = ref + np.linalg.pinv(phantom_base.K_b) @ (est.beta - phantom_base.K_b @ ref)
    model = with_parameters(phantom, phantom_reg.names, pi, "identified")
    got, true = phantom_combinations(model), phantom_combinations(phantom)
    for key, value in CAVUSOGLU.items():
        assert abs(got[key] - true[key]) <= 1e-3 * abs(true[key]), key
        assert abs(got[key] - value) <= 5e-4 * abs(value), key  # printed to 4-5 digits


def test_wls_weights_joints_by_their_noise(phantom, phantom_reg, phantom_base, helpers):
    t, q, v, a = helpers.sample(helpers.trajectory(), 10.0, rate=200.0)
    W_b = phantom_base.project(phantom_reg.matrix(q, v, a))
    true = phantom_base.from_standard(phantom_reg.reference)
    rng = np.random.default_rng(0)
    tau = W_b @ true + rng.standard_normal((t.size, 3)) * [1e-2, 1e-5, 1e-5]
    ols, wls = least_squares(W_b, tau, "ols"), least_squares(W_b, tau, "wls")
    assert np.linalg.norm(wls.beta - true) < np.linalg.norm(ols.beta - true)
    assert wls.sigma[0] > 100 * wls.sigma[1]


def test_same_pipeline_on_ur5_noise_free(ur5):
    reg = Regressor(ur5, FrictionTerms(smooth_velocity=0.05), inertial="full")
    base = base_parameters(reg)
    lo, hi = np.full(6, -2.0), np.full(6, 2.0)
    traj = ExcitingTrajectory.random(1, lo, hi, 1.5, 5.0, base_frequency=0.2, rng_or_seed=0)
    t = np.arange(0.0, 10.0, 0.02)
    ref = traj.sample(t)
    q, v, a = ref.pos[:, 0], ref.vel[:, 0], ref.acc[:, 0]
    Fv = np.linspace(0.5, 1.0, 6)
    tau_f = lambda vv: Fv * vv + 0.3 * np.tanh(vv / 0.05)  # noqa: E731
    est = identify(reg, base, simulate_data(ur5, q, v, a, t, tau_f))
    pi = np.array(reg.reference)
    for k, name in enumerate(reg.names):
        kind, _, c = name.rpartition(".")
        if kind in ("viscous", "coulomb"):
            pi[k] = Fv[ur5.actuated_names.index(c)] if kind == "viscous" else 0.3
    true = base.from_standard(pi)
    big = np.abs(true) > 1e-9 * np.abs(true).max()
    assert np.all(_rel(est.beta[big], true[big]) <= 1e-3)
    assert np.all(np.abs(est.beta[~big]) <= 1e-9)


def test_incomplete_data_is_rejected(phantom, phantom_reg, phantom_base, helpers):
    t, q, v, a = helpers.sample(helpers.trajectory(), 2.0, rate=100.0)
    raw = simulate_data(phantom, q, v, a, t, noise_q=1e-5)
    with pytest.raises(ConfigError):
        identify(phantom_reg, phantom_base, raw)
