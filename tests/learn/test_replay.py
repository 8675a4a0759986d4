"""The offline replay is the online observer: a 1 kHz simulation log replays to its estimate."""

from __future__ import annotations

import numpy as np
import pytest

from phantom_ctrl.learn import JointLog, read_joint_log, replay_segment, split_log
from phantom_ctrl.sim.build import build_estimate, build_observers, load_robot_cfg
from phantom_ctrl.sim.config import load_config
from phantom_ctrl.sim.run import simulate


@pytest.mark.parametrize("engine", ["numpy", "compiled"])
def test_replay_of_a_1khz_log_equals_the_online_estimate(tmp_path, engine):
    # exciting motion, friction and 10 % model error: the estimates are far from zero; every
    # built-in observer (the set of tests/sim/test_compiled.py's EVERY: its compiled loop)
    cfg = load_config("configs/exciting_quick.yaml", [
        "sim.log_every=1", "sim.duration=1.5", f"sim.engine={engine}", "friction.enabled=true",
        "observers=[{name: ndob, params: {method: implicit, Y: 0.2}}, gmo, eso, eso_position, "
        "dkf, smo]"])
    log = simulate(cfg)
    assert log.metadata["engine"] == engine
    # through the simulator's own Parquet log file (t, q_i, v_i, tau_cmd_i and much more)
    jl = read_joint_log(log.to_parquet(tmp_path / "log.parquet"), ("theta1", "theta2", "theta3"),
                        "/joint_states")
    np.testing.assert_array_equal(jl.tau_cmd, log["tau_cmd"][:, 0])
    split = split_log(jl, cfg.sim.dt, max_gap=5.0, min_duration_s=0.5)
    assert len(split.segments) == 1 and not split.segments[0].resampled
    robot = load_robot_cfg(cfg.robot)
    rep = replay_segment(robot, build_estimate(cfg.estimate, robot),
                         build_observers(cfg.observer_list(), robot.nv), split.segments[0],
                         cfg.sim.dt)
    for name in ("ndob", "gmo", "eso", "eso_position", "dkf", "smo"):
        online = log[f"tau_hat_{name}"][:, 0]
        assert np.abs(online).max() > 1e-3  # N·m: a real estimate, not zeros
        assert np.abs(rep.tau_hat[name] - online).max() <= 1e-12  # N·m
    np.testing.assert_allclose(rep.x, log["x"][:, 0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(rep.xdot, log["xdot"][:, 0], rtol=0, atol=1e-12)


def test_replay_output_is_read_only():
    cfg = load_config("configs/exciting_quick.yaml", ["sim.log_every=1", "sim.duration=0.6"])
    log = simulate(cfg)
    jl = JointLog("sim", np.array(log.t), log["q"][:, 0], log["tau_cmd"][:, 0], log["v"][:, 0])
    seg = split_log(jl, cfg.sim.dt, 5.0, 0.5).segments[0]
    robot = load_robot_cfg(cfg.robot)
    rep = replay_segment(robot, build_estimate(cfg.estimate, robot),
                         build_observers(cfg.observer_list(), robot.nv), seg, cfg.sim.dt)
    with pytest.raises(ValueError):
        rep.tau_hat["ndob"][0, 0] = 1.0
    with pytest.raises(ValueError):
        seg.q[0, 0] = 1.0
