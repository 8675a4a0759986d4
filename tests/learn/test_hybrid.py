"""The real-arm path on a short synthetic Panda log: identify → replay → learn → held-out
evaluation → the learn folder as the online estimator.

The log is open-loop inverse dynamics of a Panda whose bodies differ from the URDF's (masses
and inertias ×0.75–1.3, a 0.8 kg load at the flange), with asymmetric Coulomb, viscous and
offset friction, torque-sensor noise and quantised angles: what the URDF model misses is
several N·m on the big joints, and physics (base parameters + friction) can explain it.
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from phantom_ctrl.commands.learn import main as learn_main
from phantom_ctrl.errors import ConfigError
from phantom_ctrl.estimator import Estimator
from phantom_ctrl.learn import learn_from_logs
from phantom_ctrl.learning.features import model_inputs
from phantom_ctrl.model.loading import RobotCfg
from phantom_ctrl.sim.build import build_estimate, load_robot_cfg
from phantom_ctrl.sim.config import read_yaml

DURATION, HOLDOUT = 5.0, 0.25  # [s], fraction
FC = np.array([0.6, 0.6, 0.5, 0.5, 0.3, 0.3, 0.2])  # [N·m]
FV = np.array([0.4, 0.4, 0.3, 0.3, 0.1, 0.1, 0.05])  # [N·m·s/rad]
OFFSET = np.array([0.2, -0.3, 0.1, 0.3, -0.05, 0.05, 0.02])  # [N·m]


def _log(seed=0, duration=DURATION):
    robot = load_robot_cfg(RobotCfg(name="panda", ee_frame="panda_hand_tcp"))
    rng = np.random.default_rng(seed)
    true = robot.with_scaled_inertias(rng.uniform(0.75, 1.3, len(robot.body_names)))
    true = true.with_point_mass(0.8)
    t = np.arange(0.0, duration, 1e-3)
    n = robot.nv
    lo, hi = robot.pin_model.lowerPositionLimit, robot.pin_model.upperPositionLimit
    centre = 0.5 * (lo + hi)
    centre[3], centre[5] = -1.8, 1.6
    amp = np.minimum(0.3 * (hi - lo), 1.0)
    q, v, a = (np.zeros((t.size, n)) for _ in range(3))
    for i in range(n):  # three harmonics per joint, every joint over ≈ 1–2 rad
        for h in (1, 2, 3):
            w, ph, A = 2 * np.pi * 0.12 * h * (1 + 0.13 * i), rng.uniform(0, 2 * np.pi), \
                amp[i] / (2 * h)
            q[:, i] += A * np.sin(w * t + ph)
            v[:, i] += A * w * np.cos(w * t + ph)
            a[:, i] -= A * w * w * np.sin(w * t + ph)
    q += centre
    tau = np.asarray(true.inverse_dynamics(q, v, a))
    tau += FC * np.tanh(v / 0.02) + 0.1 * (v > 0) + FV * v + OFFSET  # asymmetric Coulomb
    tau += rng.normal(0.0, 0.05, tau.shape)  # torque-sensor noise [N·m]
    urdf_error = tau - np.asarray(robot.inverse_dynamics(q, v, a))
    cols = {"t": t + rng.uniform(-5e-5, 5e-5, t.size) * (t > 0)}  # stamp jitter
    cols |= {f"q_{i + 1}": np.round(q[:, i] / 1e-5) * 1e-5 for i in range(n)}
    cols |= {f"v_{i + 1}": v[:, i] + rng.normal(0.0, 1e-3, t.size) for i in range(n)}
    cols |= {f"tau_cmd_{i + 1}": tau[:, i] for i in range(n)}
    return pd.DataFrame(cols), urdf_error


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("hybrid")
    df, urdf_error = _log()
    df.to_csv(tmp / "log.csv", index=False)
    return tmp, df, urdf_error


def _cfg(**changes):
    raw = read_yaml("configs/learn_panda.yaml")
    raw["model"] = dict(raw["model"], hidden=3, max_epochs=40)
    raw["identify"] = dict(raw["identify"], smooth_velocity=[0.02, 0.1])
    raw.update(changes)
    return raw


@pytest.fixture(scope="module")
def hybrid(logs):
    tmp = logs[0]
    return learn_from_logs(_cfg(holdout=HOLDOUT), [tmp / "log.csv"], out=tmp / "hybrid")


@pytest.fixture(scope="module")
def identified(hybrid):
    return hybrid


def test_the_proxy_errs_as_a_real_arm(logs):
    """The URDF model misses several N·m on the shoulder and elbow, less on the wrist."""
    rms = np.sqrt(np.mean(logs[2] ** 2, axis=0))
    assert 1.0 < rms[1] < 10.0 and 1.0 < rms[3] < 10.0 and rms[6] < 1.0


def test_identification_on_the_training_part_generalises_to_the_held_out_part(identified):
    m = identified.metrics
    ident = m["identification"]
    assert ident["physically_consistent"] and ident["condition_number"] < 1000
    held = m["evaluation"]["held_out"]["stages"]
    train = m["evaluation"]["train"]["stages"]
    assert set(held) == {"urdf", "identified", "identified+network"}
    urdf, ident_rms = np.array(held["urdf"]["rms_Nm"]), np.array(held["identified"]["rms_Nm"])
    assert np.all(ident_rms < urdf)  # every joint better
    assert held["identified"]["improvement_over_urdf"] >= 5.0
    # not fitted to the training part alone: held-out error of the same size as in training
    assert held["identified"]["rms_over_joints"] < 2.0 * train["identified"]["rms_over_joints"]
    # the identified friction is what the log holds (Coulomb: the symmetric part of the step)
    assert ident["friction"]["smooth_velocity"] == 0.02  # the shape of the log's friction
    fr = ident["friction"]
    np.testing.assert_allclose(fr["coulomb"][:4], FC[:4] + 0.05, atol=0.08)
    np.testing.assert_allclose(fr["viscous"][:4], FV[:4], atol=0.1)


def test_the_held_out_part_is_never_trained_on(identified):
    m = identified.metrics
    held = [r for r in identified.segments if r.part == "holdout"]
    assert held and not any(r.train.any() for r in held)
    t_cut = min(r.segment.t[0] for r in held)
    assert t_cut == pytest.approx((1 - HOLDOUT) * (DURATION - 1e-3), abs=2e-3)
    assert m["n_heldout_samples"] == sum(r.segment.t.size for r in held)


def test_the_learn_folder_is_the_estimate_model_of_a_simulation(identified, logs):
    from phantom_ctrl.model.estimate import EstimateCfg

    robot = load_robot_cfg(RobotCfg(name="panda", ee_frame="panda_hand_tcp"))
    est = build_estimate(EstimateCfg(identified=str(logs[0] / "hybrid"), mass_matrix=None,
                                     model_error=0.0), robot)
    assert est.friction is not None and est.robot is not None
    np.testing.assert_allclose(est.friction.coulomb,
                               identified.metrics["identification"]["friction"]["coulomb"])
    # friction in the model: Ŝq̇ grows by F_v q̇ + F_c tanh(q̇/ε) at a moving state
    q, v = np.zeros((1, 7)), np.full((1, 7), 0.5)
    with_f = est.terms(q, v, robot.terms(q, v))
    bare = build_estimate(EstimateCfg(identified=str(logs[0] / "hybrid"), friction=False,
                                      mass_matrix=None, model_error=0.0), robot)
    diff = with_f.Cv - bare.terms(q, v, robot.terms(q, v)).Cv
    np.testing.assert_allclose(diff[0], est.friction.viscous * 0.5 + est.friction.coulomb
                               * np.tanh(0.5 / est.friction.smooth_velocity), rtol=1e-12)


def _online(folder, df, start):
    """Estimator.load(folder) over the samples from ``start`` (as a held-out check runs it)."""
    est = Estimator.load(folder)
    part = df.iloc[start:]
    t = part.t.to_numpy()
    grid = np.arange(t[0], t[-1], 1e-3)
    cols = {s: np.stack([np.interp(grid, t, part[f"{s}_{i + 1}"]) for i in range(7)], 1)
            for s in ("q", "v", "tau_cmd")}
    out = np.array([est.update(tk, cols["q"][k], cols["tau_cmd"][k], cols["v"][k]).tau_ext
                    for k, tk in enumerate(grid)])
    return est, out


def test_the_hybrid_folder_runs_online_as_evaluated_offline(hybrid, logs):
    tmp, df, _ = logs
    folder = tmp / "hybrid"
    assert {"estimator.yaml", "identified.yaml", "network.npz", "network.yaml",
            "heldout.png"} <= {p.name for p in folder.iterdir()}
    held = [r for r in hybrid.segments if r.part == "holdout"][0]
    start = int(np.searchsorted(df.t.to_numpy(), held.segment.t[0] - 1e-4))
    est, online = _online(folder, df, start)
    m = json.loads((folder / "metrics.json").read_text())["evaluation"]["held_out"]
    offline = np.sqrt(np.mean(online ** 2, axis=0))
    np.testing.assert_allclose(offline, m["stages"]["identified+network"]["rms_Nm"], rtol=0.05,
                               atol=0.01)
    assert est.missed_periods == 0 and est.repeated_stamps == 0


def test_the_network_is_kept_only_where_it_lowers_the_calibration_error(hybrid, logs):
    """On the calibration slice (held out in time from the network's fit) every kept joint's
    error went down, every dropped joint's network output is exactly zero."""
    gate = hybrid.metrics["network_gate"]
    keep = np.array(gate["keep"])
    before, after = np.array(gate["rms_without_Nm"]), np.array(gate["rms_with_Nm"])
    assert np.all(after[keep] < before[keep])
    r = hybrid.segments[0]
    nn = hybrid.model.predict(model_inputs(hybrid.model, r.replay.x, r.replay.xdot,
                                           np.asarray(r.segment.q), np.asarray(r.segment.v)))
    assert nn.shape == r.segment.q.shape and np.all(nn[:, ~keep] == 0.0)
    held = hybrid.metrics["evaluation"]["held_out"]["stages"]
    assert held["identified+network"]["rms_over_joints"] <= 1.02 * held["identified"][
        "rms_over_joints"]


def test_update_counts_missed_periods(identified, logs):
    est = Estimator.load(logs[0] / "hybrid")
    q, tau = np.zeros(7), np.zeros(7)
    for t in (0.0, 0.001, 0.002, 0.006, 0.007, 0.007):  # 3 periods missed, one stamp repeated
        e = est.update(t, q, tau, q)
    assert (est.missed_periods, est.repeated_stamps) == (3, 1)
    assert e.missed == 0


def test_a_measured_torque_enters_the_same_update(identified):
    """A measured torque is simultaneous with the state: replayed with ``torque: measured`` the
    observer's update at sample k takes τ_k, with ``commanded`` τ_(k−1) — the same replay one
    sample later (the estimator does the same: the online run above reproduces the replay)."""
    from dataclasses import replace

    from phantom_ctrl.learn.replay import replay_segment
    from phantom_ctrl.sim.build import build_observers

    r = identified.segments[0]
    seg = replace(r.segment, t=r.segment.t[:300], q=r.segment.q[:300], v=r.segment.v[:300],
                  tau_cmd=r.segment.tau_cmd[:300])
    robot = load_robot_cfg(RobotCfg(name="panda", ee_frame="panda_hand_tcp"))
    est = build_estimate(identified.config.estimate, robot)
    obs = identified.config.observer_list()
    hats = {}
    for torque in ("measured", "commanded"):
        shifted = seg if torque == "measured" else replace(
            seg, tau_cmd=np.concatenate([seg.tau_cmd[1:], seg.tau_cmd[-1:]]))
        hats[torque] = replay_segment(robot, est, build_observers(obs, 7), shifted, 1e-3,
                                      torque).tau_hat["ndob"]
    np.testing.assert_allclose(hats["commanded"], hats["measured"], rtol=0, atol=1e-12)
    other = replay_segment(robot, est, build_observers(obs, 7), seg, 1e-3, "commanded")
    assert np.abs(other.tau_hat["ndob"] - hats["measured"]).max() > 1e-6


def test_bad_learn_inputs_are_one_error_line(tmp_path, logs, capsys):
    log = logs[0] / "log.csv"
    assert learn_main(["--config", "configs/learn_panda.yaml", "--log", str(log),
                       "--holdout", "1.5", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "holdout" in err
    assert not (tmp_path / "o").exists()
    with pytest.raises(ConfigError, match="not a learn folder"):
        Estimator.load(tmp_path)


def test_test_logs_are_only_evaluated_and_the_holdout_cuts_each_log(logs):
    """``--test-log``: every segment is a 'test' part; ``holdout`` cuts a training log in time."""
    from phantom_ctrl.io.robot_logs import read_joint_log
    from phantom_ctrl.learn.config import LearnCfg
    from phantom_ctrl.learn.pipeline import _parts
    from phantom_ctrl.learn.segments import split_log

    robot = load_robot_cfg(RobotCfg(name="panda", ee_frame="panda_hand_tcp"))
    log = read_joint_log(logs[0] / "log.csv", robot.actuated_names, "/joint_states")
    split = split_log(log, 1e-3, 10, 0.5, None)
    entry = [("run", logs[0] / "log.csv", log, split)]
    parts = _parts(LearnCfg(holdout=0.5), entry, entry, robot)
    kinds = [p for _, _, p in parts]
    assert kinds == ["train", "holdout", "test"]
    train, held, test = (s for _, s, _ in parts)
    assert train.t[-1] < held.t[0] and held.t[-1] <= log.t[-1] + 1e-9
    assert abs(held.t[0] - (log.t[0] + 0.5 * (log.t[-1] - log.t[0]))) < 2e-3
    assert test.t.size == train.t.size + held.t.size
