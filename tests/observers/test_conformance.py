"""Every registered observer through the same protocol and property checks."""

from __future__ import annotations

import numpy as np
import pytest

from phantom_ctrl.errors import ConfigError, GainError, ShapeError
from phantom_ctrl.model.terms import State
from phantom_ctrl.observers import Observer, available_observers, make_observer

NAMES = available_observers()
BANDWIDTH = 95.8  # [rad/s], the NDOB's; every default is matched to it
TAU = 1.0 / BANDWIDTH  # [s]
D_CONST = np.array([0.02, -0.01, 0.015])  # [N·m]


def _start(sim, B, seed=0):
    """On-trajectory start (q = 0, q̇ = q̇_d(0)) with per-run amplitudes."""
    rng = np.random.default_rng(seed)
    amp = rng.uniform(0.15, 0.3, (B, sim.N))
    return np.zeros((B, sim.N)), amp * np.pi, amp


def test_registry_lists_all_builtin_observers():
    assert set(NAMES) == {"ndob", "gmo", "eso", "eso_position", "dkf", "smo"}


@pytest.mark.parametrize("name", NAMES)
def test_satisfies_protocol(name, sim):
    assert isinstance(make_observer(name, sim.N), Observer)


# The plant runs below are simulated once per module and watched by every observer (the
# estimate is not fed back: each observer sees what it would see in a run of its own).


@pytest.fixture(scope="module")
def free_run(sim):
    q0, v0, amp = _start(sim, 2)
    return sim.run_plant(sim.Plant(), q0, v0, sim.zero, 300, amp)


@pytest.mark.parametrize("name", NAMES)
def test_zero_disturbance_stays_zero_along_motion(name, sim, free_run):
    q0, _, amp = _start(sim, 2)
    est = sim.observe(make_observer(name, sim.N), free_run)
    assert np.ptp(q0 + amp) > 0.1  # the runs do move
    assert np.max(np.abs(est)) <= 1e-9


@pytest.fixture(scope="module")
def constant_runs(sim):
    q0, v0, amp = _start(sim, 2, seed=1)
    return {c: sim.run_plant(sim.Plant(inertia_coupling=c), q0, v0, lambda s: D_CONST, 300, amp)
            for c in (0.0, 0.3)}


@pytest.mark.parametrize("coupling", [0.0, 0.3])
@pytest.mark.parametrize("name", NAMES)
def test_constant_disturbance_converges_within_ten_time_constants(name, coupling, sim,
                                                                   constant_runs):
    run = constant_runs[coupling]
    t, est = run.t, sim.observe(make_observer(name, sim.N), run)
    late = t >= 10 * TAU
    assert np.max(np.abs(est[late] - D_CONST) / np.abs(D_CONST)) <= 0.01


D_SINE = np.array([0.01, -0.02, 0.015])  # [N·m] at the bandwidth


@pytest.fixture(scope="module")
def sine_run(sim):
    q0 = np.zeros((1, sim.N))
    return sim.run_plant(sim.Plant(), q0, q0, lambda s: D_SINE * np.sin(BANDWIDTH * s), 600)


@pytest.mark.parametrize("name", NAMES)
def test_default_minus_3db_bandwidth_matches_ndob(name, sim, sine_run):
    d0 = D_SINE
    t, est = sine_run.t, sim.observe(make_observer(name, sim.N), sine_run)
    m = t >= 0.2
    basis = np.stack([np.sin(BANDWIDTH * t[m]), np.cos(BANDWIDTH * t[m])], axis=1)
    coef, *_ = np.linalg.lstsq(basis, est[m, 0, :], rcond=None)
    gain = np.hypot(coef[0], coef[1]) / np.abs(d0)
    np.testing.assert_allclose(gain, 1 / np.sqrt(2), rtol=0.03)


@pytest.fixture(scope="module")
def batch_runs(sim):
    """A batch of B = 3 runs, and the same three runs one by one."""
    B = 3
    q0, v0, amp = _start(sim, B, seed=2)
    q0 = q0 + np.linspace(-0.2, 0.2, B)[:, None]
    dist = np.array([[0.01, 0.0, -0.02], [0.0, 0.005, 0.01], [-0.03, 0.02, 0.0]])
    plant = sim.Plant(inertia_coupling=0.2)
    batch = sim.run_plant(plant, q0, v0, lambda s: dist, 120, amp)
    ones = [sim.run_plant(plant, q0[b:b + 1], v0[b:b + 1], lambda s, b=b: dist[b], 120,
                          amp[b:b + 1]) for b in range(B)]
    return batch, ones


@pytest.mark.parametrize("name", NAMES)
def test_batch_equals_single_runs(name, sim, batch_runs):
    batch_run, ones = batch_runs
    batch = sim.observe(make_observer(name, sim.N), batch_run)
    for b, one_run in enumerate(ones):
        one = sim.observe(make_observer(name, sim.N), one_run)
        np.testing.assert_allclose(batch[:, b], one[:, 0], rtol=0, atol=1e-12)


def _record(obs, sim, steps=60, seed=3):
    """Drive ``obs`` with a fixed random sequence of states/torques; return the outputs."""
    rng = np.random.default_rng(seed)
    plant, q = sim.Plant(), rng.normal(size=(2, sim.N))
    v = rng.normal(size=(2, sim.N))
    obs.reset(State(0.0, q, v), plant.terms(q, v))
    out = []
    for k in range(1, steps + 1):
        q, v = q + 1e-3 * v, v + rng.normal(scale=0.01, size=v.shape)
        tau = rng.normal(scale=0.01, size=v.shape)
        out.append(obs.update(State(k * sim.DT, q, v), tau, plant.terms(q, v), sim.DT))
    return np.array(out)


@pytest.mark.parametrize("name", NAMES)
def test_reset_restores_the_initial_state(name, sim):
    obs = make_observer(name, sim.N)
    first = _record(obs, sim)
    _record(obs, sim, seed=9)  # a different history in between
    again = _record(obs, sim)
    assert np.max(np.abs(first)) > 0
    np.testing.assert_array_equal(first, again)


@pytest.mark.parametrize("name", NAMES)
def test_outputs_cannot_mutate_internal_state(name, sim):
    plant = sim.Plant()
    q = np.array([[0.1, -0.2, 0.3]])
    v = np.array([[0.5, 0.2, -0.4]])
    obs, twin = make_observer(name, sim.N), make_observer(name, sim.N)
    for o in (obs, twin):
        o.reset(State(0.0, q, v), plant.terms(q, v))
    tau = np.full((1, sim.N), 0.01)
    for k in range(1, 20):
        q2, v2 = q + 1e-3 * k * v, v * (1 + 0.01 * k)
        args = (State(k * sim.DT, q2, v2), tau, plant.terms(q2, v2), sim.DT)
        out, ref = obs.update(*args), twin.update(*args)
        with pytest.raises(ValueError):
            out[0, 0] = 1.0
        out = np.asarray(out)
        out.setflags(write=True)  # the caller may own the copy, but it is not the state
        out[...] = 123.0
    np.testing.assert_array_equal(obs.update(*args), twin.update(*args))
    assert np.all(np.abs(ref) < 1.0)


@pytest.mark.parametrize("name", NAMES)
def test_inputs_mutated_after_update_do_not_leak_in(name, sim):
    plant = sim.Plant()
    q, v = np.array([[0.1, -0.2, 0.3]]), np.array([[0.5, 0.2, -0.4]])
    obs, twin = make_observer(name, sim.N), make_observer(name, sim.N)
    for o in (obs, twin):
        o.reset(State(0.0, q.copy(), v.copy()), plant.terms(q, v))
    for k in range(1, 10):
        qk, vk, tau = q + 1e-3 * k * v, v * (1 + 0.01 * k), np.full((1, sim.N), 0.01)
        terms = plant.terms(qk, vk)
        a = obs.update(State(k * sim.DT, qk, vk), tau, terms, sim.DT)
        b = twin.update(
            State(k * sim.DT, qk.copy(), vk.copy()), tau.copy(), plant.terms(qk, vk), sim.DT
        )
        np.testing.assert_array_equal(a, b)
        for arr in (qk, vk, tau, terms.M, terms.Cv, terms.g):  # an engine reusing its buffers
            arr[...] = 7.0


BAD_GAINS = {
    "ndob": [{"Y": -0.1}, {"Y": 0.0}, {"Y": np.ones(2)}, {"Y": -np.eye(3)}, {"M_hat": -1e-3}],
    "gmo": [{"K_O": -95.8}, {"K_O": 0.0}, {"K_O": np.ones(4)}, {"K_O": np.ones((3, 3))}],
    "eso": [{"omega": -149.0}, {"omega": np.ones((2, 2))}, {"omega": np.nan}],
    "eso_position": [{"omega": 0.0}, {"omega": [1.0, 2.0]}],
    "dkf": [{"omega": -96.0}, {"r": 0.0}, {"q_p": -1.0}, {"r": np.ones(5)}],
    "smo": [{"K1": -95.14}, {"K2": 0.0}, {"S1": -0.1}, {"S2": np.ones(4)}, {"K1": np.ones((3, 3))}],
}


@pytest.mark.parametrize(
    ("name", "params"), [(k, p) for k, ps in BAD_GAINS.items() for p in ps], ids=str
)
def test_bad_gains_raise_gain_error_naming_the_parameter(name, params, sim):
    with pytest.raises(GainError, match=next(iter(params))):
        make_observer(name, sim.N, **params)


def test_every_observer_has_bad_gain_cases():
    assert set(BAD_GAINS) == set(NAMES)


def test_unknown_name_or_parameter_raises_config_error(sim):
    with pytest.raises(ConfigError, match="unknown observer"):
        make_observer("kalman9000", sim.N)
    with pytest.raises(ConfigError, match="ndob"):
        make_observer("ndob", sim.N, gain=1.0)


@pytest.mark.parametrize("name", NAMES)
def test_misuse_raises(name, sim):
    plant, q = sim.Plant(), np.zeros((2, sim.N))
    obs = make_observer(name, sim.N)
    with pytest.raises(ConfigError):
        obs.update(State(0.001, q, q), q, plant.terms(q, q), sim.DT)
    obs.reset(State(0.0, q, q), plant.terms(q, q))
    with pytest.raises(ShapeError):
        obs.update(State(0.001, q, q), np.zeros((1, sim.N)), plant.terms(q, q), sim.DT)
    with pytest.raises(ConfigError):
        obs.update(State(0.001, q, q), q, plant.terms(q, q), 0.0)
    with pytest.raises(ShapeError):
        obs.reset(State(0.0, np.zeros((2, 4)), q), plant.terms(q, q))
