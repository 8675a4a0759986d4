"""Per-component parity of the compiled loop's steps with the library's classes, random states.

Each compiled step (observers, friction, null-space term) is run alone, on random states of a
7-joint system with a configuration-dependent, non-diagonal M̂, against the class the NumPy
engine uses. CI runs this file once more with ``NUMBA_DISABLE_JIT=1`` (coverage of kernels).
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from numba import njit

from phantom_ctrl.controllers.compensation import NoCompensation
from phantom_ctrl.controllers.null_space import (
    NullSpaceModel,
    null_space_data,
    null_space_step,
    null_space_torque,
)
from phantom_ctrl.model.friction import StribeckFriction
from phantom_ctrl.model.terms import DynamicsTerms, State
from phantom_ctrl.observers import make_observer
from phantom_ctrl.sim.core import kernel, kernel_observers
from phantom_ctrl.sim.core.compiled import uniform
from phantom_ctrl.sim.core.lowering import initial_state, lower_observers

N, B, DT = 7, 3, 1e-3


def _spd(rng, n):
    A = rng.normal(size=(n, n))
    return A @ A.T / n + np.eye(n)


def _terms(rng, M):
    z3 = np.zeros((B, 3))
    return DynamicsTerms(M=M, Cv=rng.normal(size=(B, N)), g=rng.normal(size=(B, N)),
                         J=np.zeros((B, 3, N)), Jdot_v=z3, x=z3, xdot=z3)


def _load_oracles():
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "observers" / "oracles.py"
    spec = importlib.util.spec_from_file_location("observer_oracles", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.ORACLES


ORACLES = _load_oracles()


@njit
def _observe(ob, st, b, sample, ws, wm):
    """The loop's ``observe`` (compiled code calls it; it has no Python entry point)."""
    kernel_observers.observe(ob, st, b, sample, ws, wm)
OBSERVERS = ["ndob", "ndob_implicit", "gmo", "eso", "eso_position", "dkf", "smo", "smo_sliding"]
PARAMS = {"ndob": {"Y": 2.0}, "ndob_implicit": {"Y": 2.0, "method": "implicit"},
          "smo_sliding": {"S1": 0.05, "S2": 0.5}}


def _observer(key):
    return make_observer(key.split("_implicit")[0].replace("smo_sliding", "smo"), N,
                         **PARAMS.get(key, {}))


@pytest.mark.parametrize("const", [True, False])
@pytest.mark.parametrize("key", OBSERVERS)
def test_each_observer_class_and_loop_step_match_the_numpy_oracle(key, const):
    """The class (NumPy engine) and the loop's ``observe`` run the same compiled step; both
    against an independent NumPy version, with a constant or a varying non-diagonal M̂."""
    rng = np.random.default_rng(3)
    M0 = np.broadcast_to(_spd(rng, N), (B, N, N)).copy()
    obs = _observer(key)
    oracle = ORACLES[key.replace("_implicit", "").replace("smo_sliding", "smo")](obs)
    sim = SimpleNamespace(plant=SimpleNamespace(nv=N), settings=SimpleNamespace(dt=DT),
                          observers={key: obs}, compensation=NoCompensation())
    q0, v0 = rng.normal(size=(B, N)), rng.normal(size=(B, N))
    t0 = _terms(rng, M0)
    obs.reset(State(0.0, q0, v0), t0)
    oracle.reset(State(0.0, q0, v0), t0)
    ob, _ = lower_observers(sim, M0, const)
    ob = uniform(ob)
    st = uniform(initial_state(q0, v0, t0.Cv + t0.g, M0, q0, ob, 1))
    ws, wm = np.zeros((12, N)), np.zeros((10, 2 * N, 2 * N + 1))
    for k in range(1, 6):
        q, v = rng.normal(size=(B, N)), rng.normal(size=(B, N))
        M = M0 if const else np.stack([_spd(rng, N) for _ in range(B)])
        terms = _terms(rng, M)
        tau = rng.normal(size=(B, N))
        st.tau[:] = tau
        ref = oracle.update(State(k * DT, q, v), tau, terms, DT)
        got = obs.update(State(k * DT, q, v), tau, terms, DT)
        for b in range(B):
            n_new = terms.Cv[b] + terms.g[b]
            sample = kernel_observers.ObserverSample(
                q[b], v[b], n_new, np.linalg.inv(M[b]), np.ascontiguousarray(M[b]), const, DT)
            _observe(ob, st, b, sample, ws, wm)
        tol = 1e-9 * np.abs(ref).max()
        np.testing.assert_allclose(got, ref, rtol=0, atol=tol)
        np.testing.assert_allclose(st.hat[0], ref, rtol=0, atol=tol)


@pytest.mark.parametrize("smooth", [None, 0.05])
def test_friction_step_matches_a_numpy_stribeck_law(smooth):
    rng = np.random.default_rng(4)
    Fc, Fs = rng.uniform(0.1, 1, N), rng.uniform(1, 2, N)
    Fv, vs = rng.uniform(0, 1, N), rng.uniform(0.01, 0.1, N)
    f = StribeckFriction(Fc=Fc, Fs=Fs, Fv=Fv, vs=vs, sigma=2.0, smooth_velocity=smooth)
    V = rng.normal(scale=0.1, size=(20, N))
    V[0, :3] = 0.0  # at rest: sign(0) = 0
    s = np.sign(V) if smooth is None else np.tanh(V / smooth)
    ref = (Fc + (Fs - Fc) * np.exp(-((V / vs) ** 2))) * s + Fv * V  # Eq. (5), NumPy oracle
    np.testing.assert_allclose(f.torque(V), ref, rtol=1e-12, atol=1e-15)
    out = np.empty(N)
    kernel.stribeck_torque(f.arrays(), V[1], out)
    np.testing.assert_array_equal(out, f.torque(V[1:2])[0])
    # friction opposes motion and is odd in v
    assert np.all(f.torque(V) * V >= 0)
    np.testing.assert_allclose(f.torque(-V), -f.torque(V), rtol=0, atol=1e-15)


@pytest.mark.parametrize("projector", ["dynamic", "simple"])
def test_null_space_step_matches_null_space_torque_and_is_task_free(projector):
    rng = np.random.default_rng(5)
    J = rng.normal(size=(3, N))
    M = _spd(rng, N)
    q, v, home = rng.normal(size=N), rng.normal(size=N), rng.normal(size=N)
    K, D = rng.uniform(0, 5, N), rng.uniform(0, 2, N)
    ns = NullSpaceModel(K, D, projector == "dynamic", 0.0)
    A, law = np.linalg.inv(M), rng.normal(size=N)  # (a law's torque the term is added to)
    out = law.copy()
    null_space_step(ns, null_space_data(N), J, A, q, v, home, out)
    out -= law  # τ_null itself
    untouched = law.copy()  # a law without the term (None): nothing added
    null_space_step(None, None, J, A, q, v, home, untouched)
    np.testing.assert_array_equal(untouched, law)
    tau0 = K * (home - q) - D * v
    # NumPy oracle: f = (J M⁻¹ Jᵀ)⁻¹ J M⁻¹ τ₀ (dynamic) or (J Jᵀ)⁻¹ J τ₀ (simple)
    W = np.linalg.inv(M) if projector == "dynamic" else np.eye(N)
    f = np.linalg.solve(J @ W @ J.T, J @ W @ tau0)
    ref = tau0 - J.T @ f
    np.testing.assert_allclose(out, ref, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(null_space_torque(tau0[None], J[None], M[None], projector, 0.0)[0],
                               ref, rtol=1e-9, atol=1e-12)
    # no task-space effect: J M⁻¹ τ_null = 0 (dynamic) or J τ_null = 0 (simple)
    effect = J @ np.linalg.solve(M, out) if projector == "dynamic" else J @ out
    assert np.abs(effect).max() <= 1e-10 * np.abs(J).max() * np.abs(out).max()
