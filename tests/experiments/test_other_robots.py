"""The framework on other robots: UR5, Panda (example-robot-data) and a user's own URDF."""

from __future__ import annotations

import numpy as np
import pytest

from phantom_ctrl.experiments.paper import framework as fw
from phantom_ctrl.experiments.registry import parse_experiment
from phantom_ctrl.model.loading import load_robot
from phantom_ctrl.sim.config import read_yaml
from phantom_ctrl.sim.run import simulate


@pytest.fixture(scope="module", params=["ur5", "panda"])
def arm(request):
    _, base, params = parse_experiment(read_yaml(f"configs/{request.param}_framework.yaml"))
    assert base.robot.name == request.param
    return request.param, base, fw.run(params, base)


def _significant(m) -> np.ndarray:
    """Joints whose external torque is non-negligible: RMS above 10 % of the largest joint's."""
    return m.rms_true_Nm > 0.1 * m.rms_true_Nm.max()


def test_learned_internal_model_separates_the_external_force(arm):
    name, _, result = arm
    m = result.metrics["exciting"]  # the held-out exciting trajectory
    sig = _significant(m)
    print(f"\n{name}: NRMSE {np.round(100 * m.nrmse[sig], 1)} % on joints "
          f"{np.flatnonzero(sig) + 1}, NDOB alone {np.round(100 * m.baseline_nrmse[sig], 1)} %")
    assert sig.sum() >= 4
    assert np.all(m.nrmse[sig] <= 0.15)
    assert np.all(m.rmse_Nm[sig] < m.baseline_rmse_Nm[sig])  # better than the observer alone


def test_runs_stay_non_singular_and_near_the_home_posture(arm):
    name, base, result = arm
    robot = load_robot(name)
    for log in result.tests.values():
        q = log["q"][::10, 0]
        sigma = np.linalg.svd(robot.jacobian(q), compute_uv=False).min(axis=1)
        assert sigma.min() > 0.15  # [m]: far from the position-Jacobian singularities
        assert np.all((q > robot.q_lower) & (q < robot.q_upper))


URDF = """<?xml version="1.0"?>
<robot name="rrr">
  <link name="base"/>
  {links}
  <link name="tip"/>
  <joint name="tip_fixed" type="fixed"><parent link="l3"/><child link="tip"/>
    <origin xyz="0.3 0 0"/></joint>
</robot>
"""
LINK = """<link name="l{i}"><inertial><mass value="{m}"/><origin xyz="{c} 0 0"/>
    <inertia ixx="0.002" iyy="{I}" izz="{I}" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j{i}" type="revolute"><parent link="{parent}"/><child link="l{i}"/>
    <origin xyz="{x} 0 {z}"/><axis xyz="{axis}"/>
    <limit lower="-2.5" upper="2.5" effort="50" velocity="3"/></joint>"""


def three_dof_urdf(folder) -> str:
    """A serial yaw–pitch–pitch arm with 0.3 m links, ending in the frame ``tip``."""
    specs = [("base", "0 0 1", 0.0, 0.1, 1.0, 0.0), ("l1", "0 1 0", 0.0, 0.05, 1.0, 0.15),
             ("l2", "0 1 0", 0.3, 0.0, 0.6, 0.15)]
    links = [LINK.format(i=i + 1, parent=p, axis=a, x=x, z=z, m=m, c=c, I=0.01)
             for i, (p, a, x, z, m, c) in enumerate(specs)]
    path = folder / "rrr.urdf"
    path.write_text(URDF.format(links="\n  ".join(links)))
    return str(path)


def user_base(urdf: str) -> dict:
    return {
        "robot": {"urdf": urdf, "ee_frame": "tip", "q0": [0.0, -0.5, 1.0]},
        "estimate": {"model_error": 0.1, "mass_matrix": None},
        "friction": {"Fc": [0.05, 0.05, 0.03], "Fs": [0.06, 0.06, 0.04],
                     "Fv": [0.05, 0.05, 0.03], "vs": [0.02, 0.02, 0.02], "smooth_velocity": 0.05},
        "controller": {"stiffness": 200.0, "damping": 30.0},
        "observers": [{"name": "ndob", "params": {"Y": [4.0, 6.0, 2.0]}}],
        "trajectory": {"type": "exciting", "half_range": 0.3, "margin": 0.05, "v_max": 0.5,
                       "a_max": 2.0},
    }


def test_users_own_urdf_runs_the_framework(tmp_path):
    raw = {"experiment": "framework", "base": user_base(three_dof_urdf(tmp_path)),
           "params": {"n_train": 6, "train_duration": 10.0, "test_duration": 10.0,
                      "payload_mass": 0.5, "fourier_scale": 10.0, "skip_s": 1.0,
                      "model": {"type": "bayesian", "max_epochs": 100}}}
    _, base, params = parse_experiment(raw)
    result = fw.run(params, base)
    m = result.metrics["exciting"]
    sig = _significant(m)
    print(f"\nuser URDF: NRMSE {np.round(100 * m.nrmse, 1)} %, "
          f"NDOB alone {np.round(100 * m.baseline_nrmse, 1)} %")
    assert sig.sum() >= 2
    assert np.all(m.nrmse[sig] <= 0.25)
    assert np.all(m.rmse_Nm[sig] < m.baseline_rmse_Nm[sig])


def test_users_own_urdf_with_a_virtual_fixture(tmp_path):
    """Set point 10 mm into a wall 5 mm away: the NDOB converges to the contact torque."""
    cfg = user_base(three_dof_urdf(tmp_path))
    x0 = load_robot(cfg["robot"]["urdf"], "tip").fk(np.array(cfg["robot"]["q0"]))
    cfg.update(
        sim={"duration": 2.0, "substeps": 4},
        trajectory={"type": "setpoint", "offset": [0.0, 0.0, -0.01]},
        compensation={"source": "none"},
        disturbances=[{"type": "virtual_fixture", "point": list(x0 + [0.0, 0.0, -0.005]),
                       "normal": [0.0, 0.0, 1.0], "stiffness": 5000.0, "damping": 20.0}],
    )
    log = simulate(cfg)
    F = log["F_contact"][-20:, 0]
    assert np.all(np.isfinite(log["tau_cmd"]))
    assert F[:, 2].mean() > 0.2  # [N] the wall pushes up
    # the observer sees the lumped disturbance (contact + internal), after its ~20 ms lag
    np.testing.assert_allclose(log["tau_hat_ndob"][-20:, 0], log["tau_dist"][-20:, 0],
                               atol=0.02 * np.abs(log["tau_dist"][-20:, 0]).max() + 1e-3)
