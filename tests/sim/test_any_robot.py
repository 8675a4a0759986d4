"""The compiled loop on any robot: the plant's step, engine parity, a user URDF, speed-free.

The physics check: with friction off and every period logged, the logged motion satisfies the
plant's semi-implicit Euler step, RNEA(q_k, v_k, (v_{k+1} − v_k)/dt) = τ_cmd,k + τ_ext,k, with
the RNEA evaluated by Pinocchio itself (not by the compiled kernels the loop ran on).
"""

from __future__ import annotations

import copy

import numpy as np
import pytest

from phantom_ctrl.model.loading import load_robot
from phantom_ctrl.resources import config_dir
from phantom_ctrl.sim.config import read_yaml
from phantom_ctrl.sim.run import simulate

CONFIGS = config_dir()

# the upper arm and forearm: (mass [kg], com [m], I_xx, I_yy = I_zz [kg·m²]); the joints:
# (effort [N·m], offset [m])
PLANAR_2R = ((1.0, 0.15, 0.001, 0.008), (0.7, 0.12, 0.0007, 0.004))
PLANAR_2R_JOINTS = ((30.0, 0.0), (30.0, 0.3))


def _base(robot: str) -> dict:
    raw = read_yaml(CONFIGS / f"{robot}_framework.yaml")
    return copy.deepcopy(raw["base"])


@pytest.mark.parametrize("robot", ["ur5", "panda"])
def test_logged_motion_satisfies_the_plant_step(robot):
    cfg = _base(robot)
    cfg["friction"] = {"enabled": False}
    cfg["sim"] = dict(cfg["sim"], duration=0.4, log_every=1)
    cfg["trajectory"] = {"type": "figure_eight"}
    cfg["disturbances"] = [{"type": "payload", "mass": 1.0}, {"type": "fourier_force",
                                                              "scale": 20.0}]
    log = simulate(cfg)
    assert log.metadata["engine"] == "compiled"
    q, v = log["q"][:, 0], log["v"][:, 0]
    tau = log["tau_cmd"][:-1, 0] + log["tau_ext"][:-1, 0]
    model = load_robot(robot)  # the Pinocchio backend: RNEA by Pinocchio
    rnea = model.inverse_dynamics(q[:-1], v[:-1], (v[1:] - v[:-1]) / 1e-3)
    scale = np.abs(tau).max()
    assert np.abs(log["tau_ext"]).max() > 0.5  # the external torque is in the balance
    np.testing.assert_allclose(rnea, tau, rtol=0, atol=1e-9 * scale)


@pytest.mark.parametrize("robot", ["ur5", "panda"])
def test_compiled_loop_matches_numpy_engine_with_every_term(robot):
    cfg = _base(robot)
    cfg["sim"] = dict(cfg["sim"], duration=0.3)
    cfg["trajectory"] = dict(cfg["trajectory"], n_runs=2)
    cfg["observers"] = cfg["observers"] + ["gmo", "eso", "dkf", "smo"]
    cfg["disturbances"] = [{"type": "payload", "mass": 1.0, "rigid": True},
                           {"type": "fourier_force", "scale": 20.0}]
    compiled = simulate(cfg)
    numpy = simulate(dict(cfg, sim=dict(cfg["sim"], engine="numpy")))
    assert (compiled.metadata["engine"], numpy.metadata["engine"]) == ("compiled", "numpy")
    for name in numpy.signals:
        ref = numpy[name]
        np.testing.assert_allclose(compiled[name], ref, rtol=0,
                                   atol=1e-9 * max(np.abs(ref).max(), 1e-12), err_msg=name)


@pytest.fixture(scope="module")
def planar_urdf(tmp_path_factory, urdfs):
    path = tmp_path_factory.mktemp("urdf") / "planar_2r.urdf"
    path.write_text(urdfs.planar_arm("planar_2r", PLANAR_2R, PLANAR_2R_JOINTS, tip=0.25,
                                     links=("upper", "fore")))
    return str(path)


def test_user_urdf_two_link_arm_runs_compiled_and_tracks(planar_urdf):
    cfg = {"robot": {"urdf": planar_urdf, "ee_frame": "tip", "q0": [0.3, 1.2]},
           "sim": {"duration": 5.0, "engine": "compiled"},
           "estimate": {"model_error": 0.1, "mass_matrix": None},
           "friction": {"Fc": [0.05, 0.05], "Fs": [0.06, 0.06], "Fv": [0.05, 0.05],
                        "vs": [0.02, 0.02], "smooth_velocity": 0.05},
           "controller": {"stiffness": 400.0, "damping": 40.0},
           "observers": [{"name": "ndob", "params": {"Y": 5.0}}],
           "trajectory": {"type": "figure_eight"}}
    log = simulate(cfg)
    assert log.metadata["engine"] == "compiled"
    numpy = simulate(dict(cfg, sim=dict(cfg["sim"], engine="numpy")))
    for name in numpy.signals:
        ref = numpy[name]
        np.testing.assert_allclose(log[name], ref, rtol=0,
                                   atol=1e-9 * max(np.abs(ref).max(), 1e-12), err_msg=name)
    # the planar arm reaches the x–y part of the path: in-plane tracking error < 1 mm
    late = log.t >= 1.0
    err = np.linalg.norm((log["x"] - log["x_des"])[late, 0, :2], axis=-1)
    assert err.max() < 1e-3
