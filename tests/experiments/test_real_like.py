"""The real-like Panda log: its CSV and stamps, determinism, the true plant, the physics.

One run of the shipped quick config (3 s) through the command, by name, is shared by the
module; a second in-process run checks that the same seeds give the same bytes.
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pinocchio as pin
import pytest

from phantom_ctrl.commands.sim import main
from phantom_ctrl.components import TRAJECTORIES
from phantom_ctrl.controllers.joint_tracking import JointTrackingController
from phantom_ctrl.errors import ConfigError
from phantom_ctrl.experiments.registry import parse_experiment
from phantom_ctrl.experiments.studies import real_like_panda as rl
from phantom_ctrl.experiments.studies.logger_stamps import StampsCfg, logger_stamps
from phantom_ctrl.experiments.studies.real_like_log import read_csv, write_csv
from phantom_ctrl.model.inertia import check_inertias
from phantom_ctrl.model.loading import load_robot
from phantom_ctrl.model.terms import State
from phantom_ctrl.model.true_plant import TruePlantCfg, body_changes, true_plant
from phantom_ctrl.resources import config_dir
from phantom_ctrl.sim.build_sources import build_friction
from phantom_ctrl.sim.config import read_yaml

N = 7
QUICK = config_dir() / "real_like_panda_quick.yaml"
COLUMNS = (["t"] + [f"q_{i}" for i in range(1, N + 1)] + [f"v_{i}" for i in range(1, N + 1)]
           + [f"tau_cmd_{i}" for i in range(1, N + 1)])


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    folder = tmp_path_factory.mktemp("real_like") / "out"
    assert main(["--config", "real_like_panda_quick", "--out", str(folder), "--quiet"]) == 0
    return folder


@pytest.fixture(scope="module")
def urdf():
    return load_robot("panda")


@pytest.fixture(scope="module")
def quick():
    """(base, params) of the quick config."""
    _, base, params = parse_experiment(read_yaml(QUICK))
    return base, params


@pytest.fixture(scope="module")
def truth(out):
    return pd.read_parquet(out / "real_like_panda_truth.parquet")


def _joint(frame: pd.DataFrame, name: str) -> np.ndarray:
    return frame[[f"{name}_{i}" for i in range(1, N + 1)]].to_numpy()


def test_csv_has_exactly_the_learner_columns_and_the_outputs_exist(out):
    assert (out / "real_like_panda.csv").read_text().splitlines()[0].split(",") == COLUMNS
    for name in ("REPORT.md", "metrics.json", "metrics.md", "config.yaml"):
        assert (out / name).stat().st_size > 100, name
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["intervals_above_5ms"] == 4 and metrics["repeated_rows"] == 1


def test_stamps_jitter_long_intervals_and_the_repeated_first_sample(out, truth):
    log = read_csv(out / "real_like_panda.csv", N)
    dt, jitter = 1e-3, StampsCfg().jitter
    gaps = np.diff(log.t)
    assert log.t[0] == 0.0 and np.all(gaps > 0)
    long = gaps > 5e-3
    # four stalls of 5, 5, 6, 8 dropped samples: intervals (d + 1) ms within the jitter
    np.testing.assert_allclose(np.sort(gaps[long]), [6e-3, 6e-3, 7e-3, 9e-3], atol=2 * jitter)
    regular = gaps[~long]
    assert np.all(np.abs(regular - dt) <= 2 * jitter + 1e-9)
    assert regular.std() > 0.2 * jitter  # real jitter, not a perfect clock
    # row 1 repeats row 0's sample under a new stamp; no other row repeats its predecessor
    same = np.all(np.hstack([log.q, log.v, log.tau_cmd])[1:]
                  == np.hstack([log.q, log.v, log.tau_cmd])[:-1], axis=1)
    assert np.flatnonzero(same).tolist() == [0]
    assert truth["repeated"].to_numpy().nonzero()[0].tolist() == [1]
    np.testing.assert_array_equal(truth["t"], log.t)  # the truth file lines up with the CSV


def test_logger_stamps_are_seeded():
    a, b = logger_stamps(3000, 1e-3, StampsCfg()), logger_stamps(3000, 1e-3, StampsCfg())
    np.testing.assert_array_equal(a.t, b.t)
    c = logger_stamps(3000, 1e-3, StampsCfg(seed=1))
    assert not np.array_equal(a.index, c.index)
    with pytest.raises(ConfigError, match="quarter period"):
        logger_stamps(3000, 1e-3, StampsCfg(jitter=3e-4))


def test_same_seeds_give_the_same_bytes(out, quick, tmp_path):
    base, params = quick
    write_csv(tmp_path / "again.csv", rl.run(params, base).recorded)
    assert (tmp_path / "again.csv").read_bytes() == (out / "real_like_panda.csv").read_bytes()


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_true_plant_bodies_are_consistent_and_20_to_30_percent_off(urdf, seed):
    plant, bodies = true_plant(urdf, TruePlantCfg(seed=seed))
    check_inertias(plant.pin_model, "plant")  # mass > 0, I ≻ 0, triangle inequality
    for j in range(1, plant.pin_model.njoints):
        m, c, I_c = (bodies.pin_model.inertias[j].mass, bodies.pin_model.inertias[j].lever,
                     bodies.pin_model.inertias[j].inertia)
        sigma = 0.5 * np.trace(I_c) * np.eye(3) - I_c + m * np.outer(c, c)  # about the origin
        pseudo = np.block([[sigma, m * c[:, None]], [m * c[None], np.array([[m]])]])
        assert np.linalg.eigvalsh(pseudo).min() > 0  # the pseudo-inertia is positive definite
    for change in body_changes(urdf, bodies):
        for value in (abs(change.mass), change.com, change.inertia):
            assert 0.2 - 1e-12 <= value <= 0.3 + 1e-12, change
    q = np.random.default_rng(seed).uniform(urdf.q_lower, urdf.q_upper)
    np.testing.assert_allclose(plant.fk(q), urdf.fk(q), atol=1e-15)  # kinematics unchanged
    load = TruePlantCfg().load.mass
    total = sum(i.mass for i in plant.pin_model.inertias[1:])
    assert total == pytest.approx(sum(i.mass for i in bodies.pin_model.inertias[1:]) + load)


def test_torque_balance_of_the_true_plant_shows_the_friction_asymmetry(out, truth, quick, urdf):
    log = read_csv(out / "real_like_panda.csv", N)
    base, params = quick
    plant, _ = true_plant(urdf, params.plant)
    q, v, noise = _joint(truth, "q"), _joint(truth, "v"), _joint(truth, "tau_noise")
    tau = log.tau_cmd - noise  # measured torque − sensor noise
    next_row = np.flatnonzero(np.diff(truth["index"].to_numpy()) == 1)[1:]
    qdd = (v[next_row + 1] - v[next_row]) / 1e-3  # the integrator's own acceleration
    model, data = plant.pin_model, plant.pin_model.createData()
    rigid = np.array([pin.rnea(model, data, q[k], v[k], a)
                      for k, a in zip(next_row, qdd, strict=True)])
    fric = tau[next_row] - rigid  # M q̈ + C q̇ + g + τ_fric = τ_measured − noise
    np.testing.assert_allclose(fric, _joint(truth, "tau_fric")[next_row], atol=1e-6)
    law = build_friction(base.friction, urdf)  # asymmetric, with offsets
    np.testing.assert_allclose(fric, law.torque(v[next_row]), atol=1e-6)
    odd = build_friction(base.friction.model_copy(
        update={"Fc_negative": None, "Fs_negative": None, "offset": None}), urdf)
    miss = np.sqrt(np.mean((fric - odd.torque(v[next_row])) ** 2, axis=0))  # Eq. (5) alone
    assert miss[1] > 0.05 and miss[3] > 0.05 and np.sum(miss > 0.01) >= 5, miss


def test_urdf_model_residual_is_of_the_real_logs_size(out, truth):
    check = json.loads((out / "metrics.json").read_text())["check"]
    urdf = np.array(check["urdf_rms_Nm"])
    print(f"\nURDF residual RMS {np.round(urdf, 2)} N·m ({check['urdf_rms_all_Nm']:.2f} over "
          f"joints), LS on the test part {check['ls_rms_test_all_Nm']:.2f} N·m")
    # the real log: 0.9, 3.6, 1.6, 3.6, 0.6, 0.6, 0.3 N·m, 2.0 over joints
    assert 1.0 < urdf[1] < 8.0 and 1.0 < urdf[3] < 8.0
    assert 1.0 < check["urdf_rms_all_Nm"] < 4.0
    assert np.all(urdf[4:] < 1.5)
    true = np.sqrt(np.mean(_joint(truth, "tau_int") ** 2, axis=0))
    np.testing.assert_allclose(urdf, true, rtol=0.1)  # the filtered-q̈ estimate is faithful
    test_urdf = np.sqrt(np.mean(np.square(check["urdf_rms_test_Nm"])))
    assert check["ls_rms_test_all_Nm"] < 0.5 * test_urdf


def test_joint_tracking_on_the_reference_is_the_inverse_dynamics(urdf, quick):
    base, _ = quick
    traj, _, _ = TRAJECTORIES.build(base.trajectory, urdf, np.zeros(N), 3.0)
    ctrl = JointTrackingController(traj, N, 600.0, 50.0)
    q_d, v_d, a_d = ctrl.reference(0.7)
    terms = urdf.terms(q_d, v_d)
    tau = ctrl.compute(State(0.7, q_d, v_d), None, terms)  # type: ignore[arg-type]
    np.testing.assert_allclose(tau[0], urdf.inverse_dynamics(q_d[0], v_d[0], a_d[0]),
                               atol=1e-10)


@pytest.mark.parametrize("key, value, match", [
    ("controller", {"type": "impedance", "stiffness": 300.0}, "base.controller: not used"),
    ("estimate", {"model_error": 0.0}, "base.estimate: not used"),
    ("sim", {"duration": 2.0}, "params.duration"),
])
def test_base_sections_it_would_ignore_are_refused(key, value, match):
    raw = read_yaml(QUICK)
    raw["base"][key] = {**raw["base"].get(key, {}), **value}
    _, base, params = parse_experiment(raw)
    with pytest.raises(ConfigError, match=match):
        rl.run(params, base)
