"""Realistic sensing: the sensor steps' properties, and the loop that sees only measured signals."""

import math

import numpy as np
import pytest

from phantom_ctrl.errors import ConfigError
from phantom_ctrl.sensors import (
    SensorsCfg,
    actuate_step,
    gaussian,
    initial_sensor_state,
    measure_step,
    sensor_arrays,
)
from phantom_ctrl.sim.build import build
from phantom_ctrl.sim.config import parse_config

DT = 1e-3


def test_encoder_quantises_to_whole_counts_within_half_a_count():
    rng = np.random.default_rng(0)
    res = np.array([1e-3, 2.5e-4, 0.0])
    q = rng.uniform(-2, 2, size=(200, 3))
    qm, vm = np.empty(3), np.empty(3)
    se = sensor_arrays(SensorsCfg(), 3, DT, 0)._replace(res=res, alpha=1.0)
    for row in q:
        measure_step(se, 0, DT, row, np.zeros(3), (row.copy(), np.zeros(3)), (qm, vm))
        counts = qm[:2] / res[:2]
        np.testing.assert_allclose(counts, np.round(counts), atol=1e-9)
        assert np.all(np.abs(qm[:2] - row[:2]) <= res[:2] / 2 + 1e-15)
        assert qm[2] == row[2]  # resolution 0: exact


def test_velocity_filter_is_first_order_with_the_configured_cutoff():
    """A velocity step (a ramp in q from k = 1) reaches 1 − 1/e after τ = 1/(2π f_c)."""
    fc = 20.0
    a = sensor_arrays(SensorsCfg(velocity_cutoff=fc), 1, DT, 0)
    q_prev, v_filt = np.zeros(1), np.zeros(1)
    qm, vm = np.empty(1), np.empty(1)
    w = 0.3  # [rad/s]
    tau_steps = 1.0 / (2 * math.pi * fc) / DT
    out = []
    for k in range(200):
        q = np.array([w * max(k, 0) * DT])
        measure_step(a, k, DT, q, np.zeros(1), (q_prev, v_filt), (qm, vm))
        out.append(vm[0])
    out = np.array(out)
    assert out[0] == 0.0
    k63 = np.argmax(out >= (1 - math.exp(-1)) * w)
    assert abs(k63 - tau_steps) <= 1.0
    assert abs(out[-1] - w) < 1e-3 * w  # converges to the true velocity


def test_actuation_applies_the_command_delay_periods_later():
    for delay in (0, 1, 3):
        buf = np.zeros((delay + 1, 2))
        out = np.empty(2)
        applied = []
        for k in range(10):
            actuate_step(np.zeros(2), delay, 0, 0, k, np.array([k + 1.0, -(k + 1.0)]), buf, out)
            applied.append(out.copy())
        applied = np.array(applied)
        np.testing.assert_array_equal(applied[:delay], 0.0)  # nothing reached the motor yet
        np.testing.assert_array_equal(applied[delay:, 0], np.arange(1, 11 - delay))
        np.testing.assert_array_equal(applied[delay:, 1], -np.arange(1, 11 - delay))


def test_torque_noise_is_standard_normal_independent_and_reproducible():
    z = np.array([[gaussian(7, b, k, i) for i in range(3)] for b in range(4)
                  for k in range(3000)]).reshape(4, 3000, 3)
    assert abs(z.mean()) < 4 / math.sqrt(z.size)
    assert abs(z.std() - 1) < 0.02
    assert abs(np.mean(np.abs(z) < 1) - 0.6827) < 0.01  # the normal's 1σ mass
    flat = z.reshape(-1, 3)
    corr = np.corrcoef(flat.T)
    assert np.all(np.abs(corr - np.eye(3)) < 0.02)  # joints independent
    assert abs(np.corrcoef(z[0].ravel(), z[1].ravel())[0, 1]) < 0.03  # runs independent
    assert abs(np.corrcoef(z[0, :-1, 0], z[0, 1:, 0])[0, 1]) < 0.05  # white in time
    assert gaussian(7, 2, 100, 1) == z[2, 100, 1]
    assert gaussian(8, 2, 100, 1) != z[2, 100, 1]


def test_bad_sensor_values_are_config_errors():
    with pytest.raises(ConfigError, match="velocity_cutoff"):
        sensor_arrays(SensorsCfg(velocity_cutoff=600.0), 3, DT, 0)
    with pytest.raises(ConfigError, match="encoder_resolution"):
        sensor_arrays(SensorsCfg(encoder_resolution=[1e-4, 1e-4]), 3, DT, 0)
    with pytest.raises(ConfigError, match="torque_noise"):
        parse_config({"sensors": {"torque_noise": -1.0}})
    with pytest.raises(ConfigError, match="sensors.latency"):
        parse_config({"sensors": {"latency": 1}})


# every built-in observer, as tests/sim/test_compiled.py's EVERY: without sensors these runs
# are that file's compiled loop
EVERY = [{"name": "ndob", "params": {"method": "implicit", "Y": 0.2}}, "gmo", "eso",
         "eso_position", "dkf", "smo"]


def _run(engine, sensors, duration=1.0, friction=False, **extra):
    raw = dict(sim=dict(duration=duration, engine=engine, log_every=1),
               observers=EVERY, estimate=dict(model_error=0.1),
               friction=dict(enabled=friction), **extra)
    if sensors is not None:
        raw["sensors"] = sensors
    b = build(parse_config(raw))
    return b.simulation, b.simulation.run(b.q0, b.v0)


REALISTIC = dict(encoder_resolution=1.4e-4, velocity_cutoff=50.0, delay=2, torque_noise=1e-3)


@pytest.mark.parametrize("engine", ["compiled", "numpy"])
def test_the_log_closes_the_observers_equation_on_the_measured_state(engine):
    """τ_dist is what an observer on the measured signals should see, to round-off:

    M̂(q_m) q̈ + Ŝ(q_m, v_m) + ĝ(q_m) = τ_cmd + τ_dist, with q̈ = (v_k+1 − v_k)/dt of the true
    motion, the estimate at the *measured* state, and τ_cmd the command (the applied torque is
    delayed and noisy, the difference is internal). Also: q_meas is whole encoder counts.
    """
    sim, log = _run(engine, REALISTIC, friction=True,
                    disturbances=[dict(type="payload", mass=0.022)])
    qm, vm = log["q_meas"][:-1, 0], log["v_meas"][:-1, 0]
    qdd = np.diff(log["v"][:, 0], axis=0) / DT
    plant = sim.plant if sim.nominal is None else sim.nominal
    est = sim.estimate.terms(qm, vm, plant.terms(qm, vm))
    lhs = np.einsum("bij,bj->bi", est.M, qdd) + est.Cv + est.g
    rhs = log["tau_cmd"][:-1, 0] + log["tau_dist"][:-1, 0]
    np.testing.assert_allclose(lhs, rhs, rtol=0, atol=1e-9 * np.abs(rhs).max())
    counts = log["q_meas"] / 1.4e-4
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)
    np.testing.assert_allclose(log["x_meas"][:, 0], sim.plant.terms(
        log["q_meas"][:, 0], log["v_meas"][:, 0]).x, atol=1e-12)


def test_both_engines_run_the_same_sensors():
    """Without quantisation and friction (whose stick–slip makes round-off grow chaotically
    under delay) the two engines agree to round-off, noise and delay included."""
    sensors = dict(velocity_cutoff=50.0, delay=2, torque_noise=1e-3)
    _, a = _run("compiled", sensors)
    _, b = _run("numpy", sensors)
    assert set(a.signals) == set(b.signals)
    for name in a.signals:
        scale = max(np.abs(b[name]).max(), 1e-12)
        np.testing.assert_allclose(a[name], b[name], rtol=0, atol=1e-9 * scale, err_msg=name)


def test_exact_sensors_change_nothing_but_the_columns():
    _, ideal = _run("compiled", None, duration=0.5)
    _, exact = _run("compiled", dict(velocity="exact"), duration=0.5)
    for name in ideal.signals:
        np.testing.assert_array_equal(ideal[name], exact[name], err_msg=name)
    np.testing.assert_array_equal(exact["q_meas"], exact["q"])
    assert "q_meas" not in ideal.signals


@pytest.mark.parametrize("delay", [0, 3])
def test_the_plant_receives_the_delayed_command_plus_the_seeded_noise(delay):
    """Free of friction and disturbances, the true motion's inverse dynamics is the applied
    torque: M(q) q̈ + C(q, v) v + g(q) = τ_cmd,k−d + σ z(seed, run, k, i), sample for sample."""
    sigma = 2e-3
    sim, log = _run("compiled", dict(velocity="exact", delay=delay, torque_noise=sigma,
                                     seed=5), duration=0.3)
    q, v = log["q"][:-1, 0], log["v"][:-1, 0]
    qdd = np.diff(log["v"][:, 0], axis=0) / DT
    t = sim.plant.terms(q, v)
    applied = np.einsum("bij,bj->bi", t.M, qdd) + t.Cv + t.g
    K = applied.shape[0]
    cmd = np.zeros_like(applied)
    cmd[delay:] = log["tau_cmd"][:K - delay, 0]
    z = np.array([[gaussian(5, 0, k, i) for i in range(3)] for k in range(K)])
    np.testing.assert_allclose(applied - cmd, sigma * z, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(initial_sensor_state(
        sensor_arrays(SensorsCfg(delay=3), 3, DT, 0), np.ones((2, 3)), np.zeros((2, 3)))[2],
        np.zeros((2, 4, 3)))
