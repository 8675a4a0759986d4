"""The compiled loop against the NumPy engine, its fallbacks, errors and determinism."""

import dataclasses

import numba
import numpy as np
import pytest

from phantom_ctrl.errors import ConfigError, DivergenceError
from phantom_ctrl.sim.build import build
from phantom_ctrl.sim.config import parse_config
from phantom_ctrl.sim.core import compiled
from phantom_ctrl.sim.run import simulate
from phantom_ctrl.trajectories import ExcitingTrajectory

# toy fits of the small networks meet near-singular Levenberg-Marquardt steps
pytestmark = pytest.mark.filterwarnings("ignore::scipy.linalg.LinAlgWarning")


ANALYTIC = {"name": "phantom", "backend": "analytic"}
SMOOTH = {"smooth_velocity": 0.01}  # sign(v) at rest would amplify round-off (see below)
SIGNALS = ("q", "v", "tau_cmd", "tau_ext", "tau_int", "tau_dist", "x", "xdot", "x_des",
           "F_ext", "F_contact")


def both(cfg: dict) -> tuple:
    """The same config on the compiled loop and on the NumPy engine."""
    sim = dict(cfg.get("sim", {}))
    a = simulate(dict(cfg, robot=ANALYTIC, sim=dict(sim, engine="compiled")))
    b = simulate(dict(cfg, robot=ANALYTIC, sim=dict(sim, engine="numpy")))
    assert a.metadata["engine"] == "compiled" and b.metadata["engine"] == "numpy"
    return a, b


def assert_same(a, b, rel: float = 1e-10) -> None:
    assert list(a.signals) == list(b.signals)
    np.testing.assert_array_equal(a.t, b.t)
    for name in b.signals:
        scale = max(np.abs(b[name]).max(), 1e-12)
        assert np.abs(a[name] - b[name]).max() <= rel * scale, name


# Every built-in observer, the NDOB in its implicit form (the explicit one is the default of
# the other cases); tests/sim/test_sensors.py runs the same set, so that its loop without
# sensors is this one.
IMPLICIT_NDOB = {"name": "ndob", "params": {"method": "implicit", "Y": 0.2}}
EVERY = [IMPLICIT_NDOB, "gmo", "eso", "eso_position", "dkf", "smo"]
CASES = {
    "figure_eight_ndob": {},
    "exciting_batch": {"trajectory": {"type": "exciting", "n_runs": 4, "seed": 2}},
    "payload_fourier_human": {"disturbances": [
        {"type": "payload", "start_time": 0.3},
        {"type": "fourier_force", "scale": 0.5, "start_time": 0.1},
        {"type": "human", "direction": [0, 0, 1], "magnitude": 0.2, "t_start": 0.2,
         "t_ramp": 0.1, "t_hold": 0.2, "t_release": 0.1},
    ]},
    "joint_torques": {"disturbances": [
        {"type": "joint_torque", "torque": [1e-3, -2e-3, 5e-4]},
        {"type": "joint_torque", "torque": [-1e-3, 0, 2e-3], "external": False},
    ]},
    "halfspace_substeps": {"sim": {"substeps": 3}, "disturbances": [
        {"type": "virtual_fixture", "point": [0, 0.01, 0], "normal": [0, -1, 0]}]},
    "box_saturated": {"sim": {"saturate": True}, "disturbances": [
        {"type": "virtual_fixture", "shape": "box", "lower": [-0.05, 0.008, -0.05],
         "upper": [0.05, 0.05, 0.05], "stiffness": 5000}]},
    # (the loop of tests/controllers/test_pd_gravity.py)
    "pd_gravity_setpoint": {"controller": {"type": "pd_gravity"}, "observers": [],
                            "compensation": {"source": "none"},
                            "trajectory": {"type": "setpoint", "offset": [0.01, 0, 0]}},
    "damped_jacobian_no_friction": {"controller": {"singular_damping": 0.05},
                                    "friction": {"enabled": False}},
    # (the cases below run every observer, so that they share one compiled loop: which
    # observer compensates, the GMO's form, the model error and whether anything is
    # compensated are values, not types)
    "all_observers_gmo_compensates": {
        "observers": EVERY,
        "compensation": {"observer": "gmo"}, "disturbances": [{"type": "payload"}]},
    "all_observers_none_compensates": {
        "observers": EVERY, "compensation": {"source": "none"}, "estimate": {"model_error": 0.5}},
    "eso_compensates": {"observers": EVERY, "compensation": {"observer": "eso"}},
    "position_eso_compensates": {"observers": EVERY,
                                 "compensation": {"observer": "eso_position"}},
    # (the loop of tests/sim/test_rigid_payload.py: fixtures and the DKF have cases of their own)
    "rigid_payload": {"disturbances": [{"type": "payload", "rigid": True, "mass": 0.05}]},
    # (the loop of tests/identification/test_identified.py and test_compare.py: the
    # estimate's own robot)
    "perturbed_estimate": {"estimate": {"perturbation": {"spread": 0.3, "seed": 2}}},
    "perturbed_estimate_pd_gravity": {
        "estimate": {"perturbation": {"spread": 0.3, "seed": 2}, "model_error": 0.5},
        "controller": {"type": "pd_gravity"}, "observers": ["gmo"],
        "compensation": {"source": "none"},
        "trajectory": {"type": "setpoint", "offset": [0.01, 0, 0]}},
    "dkf_compensates_form_a_gmo": {
        "observers": ["dkf", {"name": "gmo", "params": {"form": "A"}}, IMPLICIT_NDOB, "eso",
                      "eso_position", "smo"],
        "compensation": {"observer": "dkf"}, "disturbances": [{"type": "fourier_force"}]},
}


# With the JIT off (CI's coverage run of the kernels) the loop runs as Python: a shorter
# horizon takes every branch the cases do (each source acts from t ≤ 0.3 s), in a third of the time.
PARITY_S = 0.35 if numba.config.DISABLE_JIT else 1.0  # [s]


@pytest.mark.parametrize("case", CASES)
def test_compiled_loop_matches_numpy_engine(case):
    cfg = dict(CASES[case])
    cfg["sim"] = dict({"duration": PARITY_S}, **cfg.get("sim", {}))
    cfg["friction"] = dict(SMOOTH, **cfg.get("friction", {}))
    a, b = both(cfg)
    assert_same(a, b)


def test_contact_and_payload_cases_exercise_the_ground_truth():
    # the comparison above is only meaningful if those runs feel their sources
    for case, signal in (("halfspace_substeps", "F_contact"), ("payload_fourier_human", "F_ext"),
                         ("joint_torques", "tau_ext"),
                         ("rigid_payload", "F_ext")):
        cfg = dict(CASES[case], sim=dict({"duration": 1.0}, **CASES[case].get("sim", {})))
        log = simulate(dict(cfg, robot=ANALYTIC))
        assert log.metadata["engine"] == "compiled"
        assert np.abs(log[signal]).max() > 1e-4, case


def test_with_stribeck_sign_friction_the_engines_stay_close():
    cfg = {"sim": {"duration": 1.0}, "trajectory": {"type": "exciting", "n_runs": 6, "seed": 3}}
    a, b = both(cfg)
    # sign(v) at rest turns one-ulp differences into friction flips; friction dissipates them
    assert np.abs(a["q"] - b["q"]).max() < 1e-5  # rad
    assert np.abs(a["x"] - b["x"]).max() < 1e-6  # m


def test_batch_equals_runs_one_by_one_and_repeats_bit_for_bit():
    cfg = {"robot": ANALYTIC, "sim": {"duration": 0.5, "engine": "compiled"},
           "trajectory": {"type": "exciting", "n_runs": 3, "seed": 5}}
    batch, again = simulate(cfg), simulate(cfg)
    for name in batch.signals:
        np.testing.assert_array_equal(batch[name], again[name])
    built = build(parse_config(cfg))
    sim, traj = built.simulation, built.simulation.trajectory
    a, b = traj.coefficients
    for r in range(3):
        one = ExcitingTrajectory(traj.q_center[r], a[r:r + 1], b[r:r + 1],
                                 traj.base_frequency, traj.duration)
        single = dataclasses.replace(sim, trajectory=one).run(built.q0[r], built.v0[r])
        assert single.metadata["engine"] == "compiled"
        for name in batch.signals:
            np.testing.assert_allclose(single[name][:, 0], batch[name][:, r], rtol=0,
                                       atol=1e-12, err_msg=name)


def test_threads_split_the_runs_without_changing_a_bit():
    cfg = {"robot": ANALYTIC, "sim": {"duration": 0.3},
           "trajectory": {"type": "exciting", "n_runs": 5, "seed": 2},
           "disturbances": [{"type": "virtual_fixture", "point": [0, 0.005, 0],
                             "normal": [0, -1, 0]}]}
    logs = [simulate(dict(cfg, sim={"duration": 0.3, "threads": n})) for n in (1, 2, 0, 9)]
    for log in logs[1:]:
        assert log.metadata["engine"] == "compiled"
        for name in logs[0].signals:
            np.testing.assert_array_equal(logs[0][name], log[name], err_msg=name)


def test_negative_threads_are_a_config_error():
    with pytest.raises(ConfigError, match="sim.threads"):
        simulate({"sim": {"duration": 0.05, "threads": -1}})


def test_chunking_does_not_change_the_result(monkeypatch):
    cfg = {"robot": ANALYTIC, "sim": {"duration": 0.35, "engine": "compiled"}}
    ref = simulate(cfg)
    monkeypatch.setattr(compiled, "CHUNK_PERIODS", 7)
    chunked = simulate(cfg)
    for name in ref.signals:
        np.testing.assert_array_equal(ref[name], chunked[name])


def test_ground_truth_is_consistent_on_the_compiled_loop():
    """τ_dist = M̂ q̈ + Ŝ q̇ + ĝ − τ, with q̈ = (v_{k+1} − v_k)/dt exact for semi-implicit Euler."""
    from phantom_ctrl.model.loading import load_phantom

    log = simulate({"robot": ANALYTIC, "sim": {"duration": 1.0, "log_every": 1}})
    assert log.metadata["engine"] == "compiled"
    assert not np.abs(log["tau_ext"]).any()  # no external sources: exactly zero
    q, v = log["q"][:, 0], log["v"][:, 0]
    terms = load_phantom().terms(q[:-1], v[:-1])
    lhs = 1e-3 * (v[1:] - v[:-1]) / 1e-3 + 0.9 * (terms.Cv + terms.g) - log["tau_cmd"][:-1, 0]
    scale = np.abs(log["tau_dist"]).max()
    assert scale > 1e-3
    np.testing.assert_allclose(lhs, log["tau_dist"][:-1, 0], rtol=0, atol=1e-9 * scale)


@pytest.mark.parametrize("change, reason", [
    ({"sim": {"integrator": "rk4"}}, "semi-implicit Euler"),
    ({"observers": [{"name": "gmo", "params": {"christoffel": True}}],
      "compensation": {"source": "observer", "observer": "gmo"}}, "Christoffel"),
])
def test_unsupported_components_fall_back_or_are_named(change, reason):
    cfg = dict({"robot": ANALYTIC}, **change)
    cfg["sim"] = dict({"duration": 0.05}, **change.get("sim", {}))  # [s]
    auto = simulate(cfg)
    assert auto.metadata["engine"] == "numpy"
    forced = dict(cfg, sim=dict(cfg["sim"], engine="compiled"))
    with pytest.raises(ConfigError, match=reason):
        simulate(forced)


def test_pinocchio_backend_runs_on_numpy_unless_compiled_is_forced():
    cfg = {"robot": {"name": "phantom", "backend": "pinocchio"},
           "friction": {"smooth_velocity": 0.01}, "sim": {"duration": 0.5}}
    auto = simulate(cfg)
    assert auto.metadata["engine"] == "numpy"
    forced = simulate(dict(cfg, sim=dict(cfg["sim"], engine="compiled")))
    assert forced.metadata["engine"] == "compiled"
    for name in auto.signals:
        scale = max(np.abs(auto[name]).max(), 1e-12)
        np.testing.assert_allclose(forced[name], auto[name], rtol=0, atol=1e-9 * scale)


@pytest.fixture(scope="module")
def fitted_nets():
    """A small fNN and cNN fitted to a smooth map [x, ẋ] → τ (6 → 3)."""
    from phantom_ctrl.learning import BayesianMLPRegressor, CascadeForwardRegressor

    rng = np.random.default_rng(0)
    X = rng.normal(size=(300, 6)) * [0.02, 0.02, 0.02, 0.05, 0.05, 0.05]
    y = np.tanh(X @ rng.normal(size=(6, 3)) * 20) * 0.005
    from phantom_ctrl.learning.features import FeatureRegressor

    nets = {cls.__name__: cls(hidden_layer_sizes=5, max_epochs=20, random_state=0).fit(X, y)
            for cls in (BayesianMLPRegressor, CascadeForwardRegressor)}
    inner = BayesianMLPRegressor(hidden_layer_sizes=5, max_epochs=20, random_state=0)
    nets["tanh_xdot"] = FeatureRegressor(inner, ("x", "xdot", "tanh_xdot"), 0.01).fit(X, y)
    # [x, ẋ, q, q̇] → τ with joint-angle and joint-friction terms (the PHANToM's 3 joints)
    Q = np.concatenate([rng.normal(size=(300, 3)) * 0.3, rng.normal(size=(300, 3)) * 0.05], 1)
    yq = y + 0.003 * np.sin(Q[:, :3]) + 0.002 * np.tanh(Q[:, 3:] / 0.02)
    joint = ("xdot", "q", "x", "tanh_qdot", "qdot")
    nets["joint"] = FeatureRegressor(inner, joint, 0.01, 0.02).fit(np.hstack([X, Q]), yq)
    return nets


@pytest.mark.parametrize("net", ["BayesianMLPRegressor", "CascadeForwardRegressor", "tanh_xdot",
                                 "joint"])
@pytest.mark.parametrize("source", ["learned", "observer"])
def test_learned_models_run_compiled_and_match_numpy(fitted_nets, net, source):
    cfg = {"robot": ANALYTIC, "sim": {"duration": 0.5}, "friction": SMOOTH,
           "compensation": {"source": source}, "disturbances": [{"type": "payload"}]}
    model = fitted_nets[net]
    a = simulate(dict(cfg, sim={"duration": 0.5, "engine": "compiled"}), residual_model=model)
    b = simulate(dict(cfg, sim={"duration": 0.5, "engine": "numpy"}), residual_model=model)
    assert a.metadata["engine"] == "compiled" and {"tau_nn", "tau_ext_hat"} <= set(a.signals)
    assert np.abs(a["tau_nn"]).max() > 1e-4  # the network does contribute
    # both engines log the network's predictive std (positive: noise + parameter term)
    assert {"tau_nn_std", "nn_ood"} <= set(a.signals) and (a["tau_nn_std"] > 0).all()
    assert_same(a, b)


def test_a_joint_feature_network_sees_the_measured_state_on_both_engines(fitted_nets):
    """With sensors, the network is given [x, ẋ, q, q̇] as the controller sees them (measured):
    the logged tau_nn is predict on the logged measured signals, on both engines alike, and
    attach_separation recomputes it offline from the log."""
    from phantom_ctrl.learning.features import model_inputs
    from phantom_ctrl.learning.separation import attach_separation

    model = fitted_nets["joint"]
    cfg = {"robot": ANALYTIC, "friction": SMOOTH, "compensation": {"source": "learned"},
           "sensors": {"velocity_cutoff": 30.0, "delay": 1}}
    a = simulate(dict(cfg, sim={"duration": 0.2, "engine": "compiled"}), residual_model=model)
    b = simulate(dict(cfg, sim={"duration": 0.2, "engine": "numpy"}), residual_model=model)
    assert a.metadata["engine"] == "compiled"
    assert_same(a, b)
    seen = model.predict(model_inputs(model, *(a[name][:, 0] for name in
                                               ("x_meas", "xdot_meas", "q_meas", "v_meas"))))
    true = model.predict(model_inputs(model, *(a[name][:, 0] for name in
                                               ("x", "xdot", "q", "v"))))
    np.testing.assert_allclose(a["tau_nn"][:, 0], seen, rtol=0, atol=1e-12)
    assert np.abs(a["tau_nn"][:, 0] - true).max() > 1e-9  # the measured state, not the true one
    np.testing.assert_allclose(attach_separation(a, model)["tau_nn"], a["tau_nn"], rtol=0,
                               atol=1e-12)


def test_other_learned_models_fall_back_to_numpy():
    from sklearn.dummy import DummyRegressor

    model = DummyRegressor(strategy="constant", constant=[0.0, 0.0, 0.0])
    model.fit(np.zeros((2, 6)), np.zeros((2, 3)))
    cfg = {"robot": ANALYTIC, "sim": {"duration": 0.05}}
    log = simulate(cfg, residual_model=model)
    assert log.metadata["engine"] == "numpy" and "tau_nn" in log.signals
    with pytest.raises(ConfigError, match="DummyRegressor is evaluated in Python"):
        simulate(dict(cfg, sim={"duration": 0.05, "engine": "compiled"}), residual_model=model)


def test_one_compiled_version_per_observer_set(monkeypatch):
    import inspect

    import numba

    from phantom_ctrl.sim.core import kernel

    loop, seen, signatures = kernel.run_periods, [], []
    assert list(inspect.signature(loop.py_func).parameters) == ["periods", "runs", "m", "st",
                                                                  "out", "sc"]
    none = numba.types.none

    def parts(periods, runs, m, st, out, sc):
        """Each component's type by name: the bundles' fields, flattened."""
        named = dict(m.est._asdict(), ct=m.ct, fo=m.fo, ref=m.ref, st=st)
        named.update(out._asdict(), **sc._asdict())
        return {name: numba.typeof(value) for name, value in named.items()}

    def spy(*args):
        seen.append(parts(*args))
        signatures.append(tuple(numba.typeof(a) for a in args))
        return loop(*args)

    monkeypatch.setattr(kernel, "run_periods", spy)

    def loop_type(case, **sim):
        cfg = dict(CASES[case], robot=ANALYTIC,
                   sim=dict({"duration": 0.05}, **CASES[case].get("sim", {}), **sim))
        del seen[:], signatures[:]
        assert simulate(cfg).metadata["engine"] == "compiled"
        assert all(s == seen[0] for s in seen) and len(set(signatures)) == 1
        return seen[0]

    def differ(a, b):
        return [name for name in a if a[name] != b[name]]

    ndob = loop_type("figure_eight_ndob")
    # no rigid payload, no own estimate robot, a constant M̂ (not inverted), exact sensing (no
    # sensors, no terms of a measured state): those are None
    assert ndob["rn"] == ndob["re"] == ndob["inv"] == ndob["se"] == ndob["Tm"] == none
    assert loop_type("rigid_payload")["rn"] == ndob["rp"]
    # which control law runs is part of the type: the law's model in ct and its data cd
    pd = loop_type("pd_gravity_setpoint")
    law = ndob["ct"].types[ndob["ct"].fields.index("law")]
    assert law.instance_class.__name__ == "ImpedanceModel"
    assert pd["ct"].types[-1].instance_class.__name__ == "PDGravityModel"
    assert pd["cd"] != ndob["cd"]
    # uniform argument types: the same observers with other gains, saturation or horizon
    # share one compiled loop
    assert loop_type("figure_eight_ndob", duration=0.08, saturate=True) == ndob
    # whether a run has fixtures is part of its type (only the forces bundle differs); which
    # fixtures, how many and the substeps are not
    box = loop_type("box_saturated")
    assert differ(ndob, box) == ["fo"]
    assert ndob["fo"].types[-1] == none
    assert loop_type("halfspace_substeps") == box
    # which observers run is part of the loop's type: only the observers' parameters (ob)
    # and state (st) differ, where an absent observer's fields are None
    every = loop_type("all_observers_gmo_compensates")
    assert loop_type("all_observers_none_compensates") == every
    assert differ(ndob, every) == ["ob", "st"]
    ob, st = ndob["ob"], ndob["st"]
    assert ob.types[ob.fields.index("gm_a")] == none
    assert ob.types[ob.fields.index("nd_Y")] != none
    assert st.types[st.fields.index("gm_v")] == none
    assert every["st"].types[st.fields.index("gm_v")] != none
    last = signatures[0]
    loop_type("figure_eight_ndob")
    assert {signatures[0], last} <= set(loop.signatures)


def test_numpy_engine_is_kept_when_asked():
    log = simulate({"robot": ANALYTIC, "sim": {"duration": 0.05, "engine": "numpy"}})
    assert log.metadata["engine"] == "numpy"


def test_unknown_engine_is_a_config_error():
    with pytest.raises(ConfigError, match="sim.engine"):
        simulate({"sim": {"duration": 0.05, "engine": "jit"}})


@pytest.mark.parametrize("engine", ["compiled", "numpy"])
def test_divergence_is_reported_with_the_same_time_by_both_engines(engine):
    # a huge joint torque throws joint 1 past its limit
    cfg = {"robot": ANALYTIC, "sim": {"duration": 2.0, "engine": engine},
           "compensation": {"source": "none"},
           "disturbances": [{"type": "joint_torque", "torque": [2.0, 0, 0]}]}
    with pytest.raises(DivergenceError, match="run 0 joint 1") as err:
        simulate(cfg)
    other = dict(cfg, sim=dict(cfg["sim"], engine="numpy" if engine == "compiled" else "compiled"))
    with pytest.raises(DivergenceError) as err2:
        simulate(other)
    assert err.value.t == pytest.approx(err2.value.t, abs=1e-12)
    assert 0 < err.value.t < 2.0


def test_an_observer_subclass_keeps_the_compiled_form_unless_it_overrides_update():
    from phantom_ctrl.observers import NonlinearDisturbanceObserver
    from phantom_ctrl.observers.base import compiled_form

    class TunedNDOB(NonlinearDisturbanceObserver):
        """Only other defaults."""

    class PythonNDOB(NonlinearDisturbanceObserver):
        def update(self, state, tau_applied, terms, dt):
            return super().update(state, tau_applied, terms, dt)

    assert compiled_form(TunedNDOB(3)) is NonlinearDisturbanceObserver
    assert compiled_form(PythonNDOB(3)) is None
    from phantom_ctrl.sim.build import build
    from phantom_ctrl.sim.config import parse_config
    from phantom_ctrl.sim.core.lowering import robot_forms, unsupported_reason

    sim = build(parse_config({"sim": {"duration": 0.01}})).simulation
    sim.observers = {"ndob": PythonNDOB(3)}
    assert "PythonNDOB" in unsupported_reason(sim, robot_forms(sim))


@pytest.mark.parametrize("engine", ["numpy", "compiled"])
def test_an_unstable_explicit_ndob_is_a_build_time_error_on_either_engine(engine):
    from phantom_ctrl.errors import GainError
    from phantom_ctrl.sim.build import build
    from phantom_ctrl.sim.config import parse_config

    # Y = 10 N·m·s/rad with M̂ = 1e-3 kg·m²: L·dt = 10 ≥ 2, explicit Euler diverges
    cfg = parse_config({"sim": {"duration": 0.01, "engine": engine},
                        "observers": [{"name": "ndob", "params": {"Y": 10.0}}]})
    with pytest.raises(GainError, match="ndob.*explicit Euler is unstable"):
        build(cfg)
    stable = parse_config({"sim": {"duration": 0.01, "engine": engine},
                           "observers": [{"name": "ndob", "params": {"Y": 10.0,
                                                                     "method": "implicit"}}]})
    build(stable)  # the implicit form is stable for any gain


def test_acceleration_domain_flags_agree_on_both_engines_and_offline(fitted_nets):
    """With a training acceleration range on the network, the compiled loop, the NumPy
    engine and attach_separation on the same log flag the same samples, for the same
    reasons (std, acceleration), from the same estimated q̈."""
    import copy

    from phantom_ctrl.learning.separation import attach_separation

    model = copy.deepcopy(fitted_nets["BayesianMLPRegressor"])
    cfg = {"robot": ANALYTIC, "sim": {"duration": 0.5}, "friction": SMOOTH,
           "disturbances": [{"type": "payload"}]}
    plain = simulate(cfg)
    model.qdd_bound_ = np.zeros(3)
    probe = attach_separation(plain, model)["qdd_nn"]  # the q̈ the check estimates
    model.qdd_bound_ = np.median(np.abs(probe), axis=(0, 1))  # about half the samples out
    a = simulate(dict(cfg, sim={"duration": 0.5, "engine": "compiled"}), residual_model=model)
    b = simulate(dict(cfg, sim={"duration": 0.5, "engine": "numpy"}), residual_model=model)
    assert {"qdd_nn", "nn_ood_std", "nn_ood_acc"} <= set(a.signals)
    assert set(np.unique(a["nn_ood_acc"])) == {0.0, 1.0}  # the check does fire, not always
    np.testing.assert_array_equal(a["nn_ood"], np.maximum(a["nn_ood_std"], a["nn_ood_acc"]))
    assert_same(a, b)
    offline = attach_separation(plain, model)
    for name in ("qdd_nn", "nn_ood", "nn_ood_std", "nn_ood_acc"):
        np.testing.assert_allclose(offline[name], a[name], rtol=0, atol=1e-9, err_msg=name)
