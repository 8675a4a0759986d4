"""The online estimator: the simulator's online estimate replayed sample for sample."""

import dataclasses

import numpy as np
import pytest

from phantom_ctrl.errors import ShapeError
from phantom_ctrl.estimator import Estimator
from phantom_ctrl.learning.domain import acceleration_rows, fit_acceleration_range
from phantom_ctrl.learning.factory import ModelCfg, make_regressor
from phantom_ctrl.learning.force import task_force
from phantom_ctrl.learning.separation import std_model
from phantom_ctrl.sim.build import build
from phantom_ctrl.sim.config import parse_config

# The NDOB alone: the estimator's step is then that of docs/learn_from_logs.md's folder, and
# the simulator's loop that of tests/sim/test_compiled.py's learned-model case (one
# compilation each in the suite); the loop's observer sets are tested there.
RAW = dict(sim=dict(duration=1.0, log_every=1), observers=["ndob"],
           estimate=dict(model_error=0.1, mass_matrix=0.001),
           disturbances=[dict(type="payload", mass=0.022)])

#: A test of the step run as Python (no compilation, bounds checked): CI's JIT-off stage
#: runs it (.ci/run); skipped in the ordinary suite.
JIT_OFF = pytest.mark.skipif(not __import__("numba").config.DISABLE_JIT,
                             reason="the step run as Python: CI's JIT-off stage runs this test")


@pytest.fixture(scope="module")
def online():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(300, 6)) * [0.02, 0.02, 0.02, 0.1, 0.1, 0.1]
    model = make_regressor(ModelCfg(type="bayesian", hidden=4, max_epochs=20, random_state=0))
    model.fit(X, np.tanh(X[:, :3] * 30) * 0.01)
    b = build(parse_config(RAW), residual_model=model)
    # a training acceleration range that about half of this run's samples exceed
    qdd = acceleration_rows(b.simulation.run(b.q0, b.v0)["v"], 1e-3)
    fit_acceleration_range(model, None)  # nothing to fit: unchanged
    std_model(model).qdd_bound_ = np.median(np.abs(qdd), axis=(0, 1))
    log = b.simulation.run(b.q0, b.v0)
    return model, log, Estimator.from_config(RAW, model=model)


def test_the_estimator_reproduces_the_simulators_online_estimate(online):
    """Fed the logged (q, v, τ_cmd) of a 1 kHz run, the estimator returns the loop's own
    τ̂_ndob, NN and τ̂_ext exactly (the same compiled steps, the same order), and a force
    whose Jᵀ F reproduces τ̂_ext (square J, small damping); its out-of-domain flags (std and
    acceleration, from the same estimated q̈) are the loop's."""
    model, log, est = online
    est.reset(log["q"][0, 0], log["v"][0, 0])
    q, v, tau = log["q"][:, 0], log["v"][:, 0], log["tau_cmd"][:, 0]
    got = [est.update(log.t[k], q[k], tau[k], v[k]) for k in range(len(log.t))]
    assert "tau_nn_std" in log.signals  # the loop logs the network's predictive std
    for field, key in (("tau_observer", "tau_hat_ndob"), ("tau_nn", "tau_nn"),
                       ("tau_ext", "tau_ext_hat"), ("tau_nn_std", "tau_nn_std"),
                       ("out_of_domain", "nn_ood"), ("qdd", "qdd_nn"),
                       ("out_of_domain_std", "nn_ood_std"), ("out_of_domain_acc", "nn_ood_acc")):
        a = np.array([getattr(e, field) for e in got], dtype=float)
        np.testing.assert_allclose(a, log[key][:, 0], rtol=0,
                                   atol=1e-12 * max(np.abs(log[key]).max(), 1.0), err_msg=field)
    assert set(np.unique(log["nn_ood_acc"])) == {0.0, 1.0}  # the check fires, not always
    last = got[-1]  # a whole frozen Estimate: every field set, replace and freeze work
    assert [f.name for f in dataclasses.fields(last)] == list(vars(last))
    assert dataclasses.replace(last, missed=2).missed == 2 and last.missed == 0
    with pytest.raises(dataclasses.FrozenInstanceError):
        last.t = 0.0  # type: ignore[misc]
    sim = build(parse_config(RAW)).simulation
    J = sim.plant.terms(q, v).J
    F = np.array([e.F_ext for e in got])
    tau_ext = np.array([e.tau_ext for e in got])
    np.testing.assert_allclose(np.einsum("bji,bj->bi", J, F), tau_ext, rtol=0,
                               atol=1e-4 * np.abs(tau_ext).max())
    # one force mapping: the offline task_force of the same τ̂_ext at the same J
    np.testing.assert_allclose(F, task_force(J, tau_ext), rtol=0, atol=1e-12 * np.abs(F).max())


def test_velocity_from_the_angles_when_none_is_given(online):
    """Without v the estimator differences and filters the angles; on a smooth motion its
    velocity follows the true one within the filter's lag, and the estimates stay close."""
    _, log, est = online
    est.reset(log["q"][0, 0])
    q, tau = log["q"][:, 0], log["tau_cmd"][:, 0]
    got = [est.update(log.t[k], q[k], tau[k]) for k in range(len(log.t))]
    v_hat = np.array([e.v for e in got])
    v = log["v"][:, 0]
    late = slice(100, None)
    assert np.sqrt(np.mean((v_hat[late] - v[late]) ** 2)) < 0.1 * np.sqrt(np.mean(v ** 2))
    tau_hat = np.array([e.tau_observer for e in got])
    err = np.sqrt(np.mean((tau_hat[late] - log["tau_hat_ndob"][late, 0]) ** 2))
    assert err < 0.2 * np.sqrt(np.mean(log["tau_hat_ndob"][late, 0] ** 2))


def test_bad_input_is_a_shape_error(online):
    _, _, est = online
    with pytest.raises(ShapeError, match="q0"):
        est.reset(np.zeros(2))
    with pytest.raises(ShapeError, match="NaN"):
        est.reset(np.array([0.0, np.nan, 0.0]))


def test_a_joint_feature_network_gets_the_estimators_q_and_v():
    """A network on [x, ẋ, q, q̇] returns in the estimator what it returns in the loop."""
    rng = np.random.default_rng(1)
    X = rng.normal(size=(200, 12)) * np.repeat([0.02, 0.1, 0.3, 0.1], 3)  # [x, ẋ, q, q̇]
    model = make_regressor(ModelCfg(hidden=3, max_epochs=10, features=["x", "q", "tanh_qdot"]))
    model.fit(X, np.sin(X[:, 6:9]) * 0.01 + np.tanh(X[:, 9:] / 0.02) * 0.002)
    raw = dict(RAW, sim=dict(duration=0.2, log_every=1))
    b = build(parse_config(raw), residual_model=model)
    log = b.simulation.run(b.q0, b.v0)
    est = Estimator.from_config(raw, model=model)
    q, v, tau = log["q"][:, 0], log["v"][:, 0], log["tau_cmd"][:, 0]
    est.reset(q[0], v[0])
    got = np.array([est.update(log.t[k], q[k], tau[k], v[k]).tau_nn for k in range(len(q))])
    assert np.abs(got).max() > 1e-4
    np.testing.assert_allclose(got, log["tau_nn"][:, 0], rtol=0, atol=1e-12)


@JIT_OFF
def test_the_estimator_runs_with_the_jit_disabled():
    """With NUMBA_DISABLE_JIT the step runs as Python on a plain record of its arrays."""
    est = Estimator.from_config({"robot": {"name": "phantom"}})
    q = np.array([0.1, 0.2, 0.3])
    got = [est.update(1e-3 * k, q, np.zeros(3)) for k in range(5)]
    for e in got:
        np.testing.assert_array_equal(e.tau_ext, e.tau_observer - e.tau_nn)
    assert np.all(np.isfinite([e.F_ext for e in got]))


@JIT_OFF
def test_with_several_observers_the_first_listed_is_separated():
    """Each observer alone and the pair in either order: the pair's τ̂_observer (and so τ̂_ext)
    is that of its first observer alone. (Run as Python: each set would be one more
    compilation of the step.)"""
    def estimates(observers):
        est = Estimator.from_config(dict(RAW, observers=observers))
        q = np.array([0.1, 0.2, 0.3])
        tau = np.array([0.01, -0.02, 0.005])  # [N·m]
        return np.array([est.update(1e-3 * k, q + 1e-3 * k, tau).tau_observer
                         for k in range(8)])

    ndob, gmo = estimates(["ndob"]), estimates(["gmo"])
    assert np.abs(ndob - gmo).max() > 1e-9  # the two observers differ here
    np.testing.assert_array_equal(estimates(["ndob", "gmo"]), ndob)
    np.testing.assert_array_equal(estimates(["gmo", "ndob"]), gmo)


def test_update_takes_any_array_like_as_its_float64_copy(online):
    """update converts what it is given (another dtype, a strided view, a list) before the
    compiled step reads it: the estimates are those of the contiguous float64 arrays."""
    model = online[0]  # (the module's estimator configuration: its compiled step is cached)
    a, b = (Estimator.from_config(RAW, model=model) for _ in range(2))
    q = np.array([[0.1, 0.2, 0.3], [0.12, 0.19, 0.31], [0.15, 0.17, 0.33]])
    wide = np.repeat(q, 2, axis=1)  # q[k] is wide[k, ::2], a strided view
    for k in range(3):
        e_a = a.update(1e-3 * k, q[k], np.array([0.01, 0.0, -0.01]))
        e_b = b.update(1e-3 * k, wide[k, ::2], [0.01, 0, -0.01])
        np.testing.assert_array_equal(e_a.tau_observer, e_b.tau_observer)
    with pytest.raises(ShapeError, match="v: expected 3"):
        a.update(0.004, q[0], np.zeros(3), v=np.zeros(2))


def test_a_read_only_start_state_reuses_the_compiled_step(online):
    """reset copies q0 and v0: a read-only array (a log's column, a message buffer) is
    another array type for Numba, which would compile the step once more (seconds) and
    store that version in the cache beside the writable one."""
    from phantom_ctrl.estimator import _step

    _, log, est = online
    est.reset(log["q"][0, 0].copy(), log["v"][0, 0].copy())
    before = set(_step.overloads)
    q0, v0 = (np.array(log[key][0, 0]) for key in ("q", "v"))
    for a in (q0, v0):
        a.flags.writeable = False
    est.reset(q0, v0)
    assert set(_step.overloads) == before
    e = est.update(0.0, q0, np.zeros(3), v0)
    assert np.all(np.isfinite(e.tau_observer))


def test_update_into_takes_its_own_buffers_and_fresh_read_only_arrays_alike(online):
    """update_into gives update's estimates whether it is handed the same buffers every call
    (the compiled step called directly) or new read-only arrays (another Numba type, passed
    without compiling the step again)."""
    from phantom_ctrl.estimator import _step

    model, log, est = online
    q, v, tau = (np.array(log[key][:, 0]) for key in ("q", "v", "tau_cmd"))
    own, fresh = (Estimator.from_config(RAW, model=model) for _ in range(2))
    for e in (est, own, fresh):
        e.reset(q[0], v[0])
    before = set(_step.overloads)
    buffers = np.empty(3), np.empty(3), np.empty(3)
    for k in range(50):
        want = est.update(log.t[k], q[k], tau[k], v[k])
        for buf, x in zip(buffers, (q[k], tau[k], v[k]), strict=True):
            buf[:] = x
        got = own.update_into(buffers[0], buffers[1], buffers[2])
        np.testing.assert_array_equal(got[0], want.tau_observer)
        np.testing.assert_array_equal(got[2], want.tau_ext)
        read_only = [x.copy() for x in (q[k], tau[k], v[k])]
        for x in read_only:
            x.flags.writeable = False
        got = fresh.update_into(*read_only)
        np.testing.assert_array_equal(got[0], want.tau_observer)
        np.testing.assert_array_equal(got[1], want.tau_nn)
    assert set(_step.overloads) == before
