"""Sanity warnings: runs that make little physical sense say so, one line each, in the metrics."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

from phantom_ctrl.commands.sim import main
from phantom_ctrl.io.log import RunLog
from phantom_ctrl.learning.mapminmax import MapMinMax
from phantom_ctrl.model.home import home_posture
from phantom_ctrl.model.loading import load_robot
from phantom_ctrl.sim import sanity


def log_of(q, x=None, x_des=None, **extra) -> RunLog:
    """A RunLog (K, 1, d) from per-sample arrays (K, d)."""
    K = q.shape[0]
    x = np.zeros((K, 3)) if x is None else x
    sig = {"q": q, "x": x, "x_des": x if x_des is None else x_des, "xdot": np.zeros((K, 3)),
           "F_ext": np.zeros((K, 3)), "F_contact": np.zeros((K, 3)),
           "tau_ext": np.zeros_like(q), **extra}
    return RunLog(np.arange(K) * 0.01, {k: np.asarray(v, float)[:, None, :]
                                         for k, v in sig.items()})


#: The Kinova stretched straight up (the middle of its joint ranges) [rad].
UPRIGHT = [0.0, np.pi, np.pi, 0.0, np.pi, 0.0]
#: Bent 0.02 rad at the elbow: near-singular at the finger tip (σ_min ≈ 6 mm), not refused.
BENT = [0.0, np.pi, np.pi + 0.02, 0.0, np.pi, 0.0]


def test_a_singular_start_posture_is_reported_and_the_home_postures_are_not():
    kinova, ur5 = load_robot("kinova"), load_robot("ur5")
    line = sanity.singular_start(kinova, np.array(UPRIGHT))
    assert line is not None and "near-singular" in line and " m " in line
    assert sanity.singular_start(ur5, home_posture(ur5)) is None
    assert sanity.singular_start(kinova, home_posture(kinova)) is None  # chosen for σ_min


def test_a_path_error_only_counts_while_no_external_force_acts():
    K = 50
    err = np.zeros((K, 3))
    err[:, 1] = 0.02  # 20 mm off the path in y
    line = sanity.unreachable_path(log_of(np.zeros((K, 3)), x=err, x_des=np.zeros((K, 3))))
    assert line is not None and "20.0 mm" in line
    pushed = log_of(np.zeros((K, 3)), x=err, x_des=np.zeros((K, 3)),
                    F_contact=np.ones((K, 3)))
    assert sanity.unreachable_path(pushed) is None  # a contact explains the error
    assert sanity.unreachable_path(log_of(np.zeros((K, 3)))) is None


def test_null_space_drift_is_reported_on_redundant_robots_only():
    t = np.linspace(0.0, 1.0, 100)[:, None]
    q = np.zeros((100, 6))
    q[:, 4:5] = 2.7 * t  # the wrist drifts 2.7 rad
    line = sanity.null_space_drift(log_of(q))
    assert line is not None and "joint 5" in line and "2.70 rad" in line
    assert sanity.null_space_drift(log_of(q[:, :3])) is None  # no null space with n = 3
    assert sanity.null_space_drift(log_of(0.1 * q)) is None


def test_samples_outside_the_learned_domain_are_reported():
    class Model:
        x_map_ = MapMinMax.fit(np.vstack([np.zeros(6), np.ones(6)]))

    inside = log_of(np.zeros((20, 3)), x=np.full((20, 3), 0.5))
    outside = log_of(np.zeros((20, 3)), x=np.full((20, 3), 2.0))
    assert sanity.outside_domain(inside, Model()) is None
    line = sanity.outside_domain(outside, Model())
    assert line is not None and "100.0 %" in line
    assert sanity.outside_domain(outside, object()) is None  # no recorded range: no claim


def test_the_cli_prints_each_warning_once_and_writes_them_into_the_metrics(tmp_path, capsys):
    cfg = tmp_path / "cfg.yaml"
    cfg.write_text(yaml.safe_dump({"robot": {"name": "kinova", "q0": BENT},
                                   "friction": {"enabled": False},
                                   "sim": {"duration": 0.2, "engine": "numpy"}}))
    assert main(["--config", str(cfg), "--out", str(tmp_path / "o"), "--quiet"]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    metrics = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert err == [f"warning: {w}" for w in metrics["warnings"]]
    assert any("near-singular" in w for w in metrics["warnings"])


@pytest.mark.parametrize("rms_true", [[1.0, 0.0, 2.0], [0.5, 0.5, 0.5]])
def test_nrmse_tables_print_a_dash_and_a_footnote_for_joints_without_external_torque(rms_true):
    from phantom_ctrl.experiments.tables import nrmse_header, nrmse_row, nrmse_table
    from phantom_ctrl.learning.separation import NO_TORQUE_NOTE, separation_metrics

    rng = np.random.default_rng(0)
    tau_ext = rng.standard_normal((200, 3)) * np.asarray(rms_true)
    m = separation_metrics(tau_ext + 0.1, tau_ext, tau_ext + 0.2)
    table = nrmse_table([nrmse_header(["set"], 3), nrmse_row(["test"], m.nrmse)])
    assert "nan" not in table
    undefined = 0.0 in rms_true
    assert ("| — |" in table) == undefined and table.endswith(NO_TORQUE_NOTE) == undefined


def test_experiments_report_their_start_pose_and_each_test_path():
    """An experiment's warnings: the base config's start pose and, per test log, the path
    (prefixed by the test's name), as the simulation CLI reports them for one run."""
    from types import SimpleNamespace

    from phantom_ctrl.sim.config import parse_config

    K = 50
    x_des = np.zeros((K, 3))
    x = x_des.copy()
    x[:, 0] = 0.02  # 20 mm off the path with no external force acting
    result = SimpleNamespace(tests={"figure_eight": log_of(np.zeros((K, 7)), x, x_des)},
                             model=None)
    base = parse_config({"robot": {"name": "kinova", "q0": BENT}, "friction": {"enabled": False}})
    warnings = sanity.experiment_warnings(base, result)
    assert any("near-singular" in w for w in warnings)
    assert any(w.startswith("figure_eight: ") and "mm" in w for w in warnings)
    regular = parse_config({"robot": {"name": "phantom"}})
    assert sanity.experiment_warnings(regular, SimpleNamespace()) == []
