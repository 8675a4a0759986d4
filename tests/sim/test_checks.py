"""Checks before the first period: each refuses what cannot run, in one line, and says why.

A test per check (start posture, plant step, observers, reference) and for the report a
divergence carries. The PHANToM cases build in milliseconds; the Kinova loads in about 2 s.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
import yaml

from phantom_ctrl.commands.sim import main
from phantom_ctrl.controllers.pd_gravity import PDGravityController
from phantom_ctrl.errors import ConfigError, DivergenceError, GainError
from phantom_ctrl.sim.build import build
from phantom_ctrl.sim.checks import Finding, PreflightReport
from phantom_ctrl.sim.checks.reference import reference_finding
from phantom_ctrl.sim.checks.stability import period_map, plant_step, spectral_radius
from phantom_ctrl.sim.config import parse_config
from phantom_ctrl.sim.settings import SimSettings
from phantom_ctrl.trajectories.setpoint import JointSetPoint

UPRIGHT = [0.0, np.pi, np.pi, 0.0, np.pi, 0.0]  # [rad] the Kinova stretched straight up


def kinova(q0, ee_frame=None) -> dict:
    robot = {"name": "kinova", "q0": list(q0)}
    if ee_frame is not None:
        robot["ee_frame"] = ee_frame
    return {"robot": robot, "sim": {"duration": 2.0}, "estimate": {"model_error": 0.1},
            "friction": {"enabled": False}, "controller": {"type": "impedance"},
            "observers": ["ndob"], "trajectory": {"type": "figure_eight"}}


def test_the_upright_kinova_with_its_end_effector_link_is_refused_in_one_line(tmp_path,
                                                                              capsys):
    cfg = tmp_path / "kinova.yaml"
    cfg.write_text(yaml.safe_dump(kinova(UPRIGHT, "j2s6s200_end_effector")))
    out = tmp_path / "out"
    assert main(["--config", str(cfg), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: robot.q0: ") and "Traceback" not in err[0]
    line = err[0]
    assert "singular" in line and "σ_min = " in line and " m, below 0.00333 m" in line
    sigma = float(line.split("σ_min = ")[1].split(" m")[0])
    assert sigma < 1e-10  # [m] the stretched arm: the position Jacobian has rank 1
    assert "robot.q0" in line.split(";")[1] and "robot.ee_frame" in line  # the remedies
    assert not out.exists()


def test_a_slightly_bent_start_is_a_warning_and_the_default_posture_none():
    bent = list(UPRIGHT)
    bent[2] += 0.02  # [rad]: σ_min ≈ 6 mm at the finger tip, between λ/3 and λ
    built = build(parse_config(kinova(bent)))
    assert "near-singular" in built.warnings[0] and " m (< 0.01 m)" in built.warnings[0]
    raw = kinova(bent)
    del raw["robot"]["q0"]
    assert build(parse_config(raw)).warnings == []  # the conditioned default start posture


def test_gains_that_make_the_plant_step_unstable_are_refused_with_the_remedy():
    with pytest.raises(GainError, match="plant's step is unstable") as info:
        build(parse_config({"controller": {"stiffness": 1e7}, "sim": {"duration": 0.1}}))
    assert "lower the controller's stiffness and damping" in str(info.value)
    assert "ω = " in str(info.value) and "rad/s" in str(info.value)


def test_the_plant_step_check_names_the_substeps_that_make_it_stable():
    # J = I, M = I, K = 3/dt², D = 0.9/dt: the held torque over one Euler step overshoots,
    # two substeps (c = 3/4) are stable: 4 − 2δ + κ(1 − 2c) > 0 and δ > κ(1 − c)
    dt = 1e-3
    sim = SimpleNamespace(controller=PDGravityController(3.0 / dt**2, 0.9 / dt),
                          settings=SimSettings(duration=1.0))
    found = plant_step(sim, np.eye(3), np.eye(3), np.eye(3))
    assert found.level == "error" and "needs sim.substeps ≥ 2 or lower gains" in found.message
    two = SimSettings(duration=1.0, substeps=2)
    assert plant_step(SimpleNamespace(controller=sim.controller, settings=two), np.eye(3),
                      np.eye(3), np.eye(3)).level == "ok"


@pytest.mark.parametrize("substeps", [1, 3])
def test_the_period_map_is_the_held_torque_integrated_in_substeps(substeps):
    rng = np.random.default_rng(0)
    n, dt = 4, 1e-3
    A = rng.normal(size=(n, n))
    M, K, D = A @ A.T + n * np.eye(n), 50.0 * np.eye(n), 3.0 * np.eye(n)
    q, v = rng.normal(size=n), rng.normal(size=n)
    tau = -K @ q - D @ v
    qs, vs, h = q.copy(), v.copy(), dt / substeps
    for _ in range(substeps):  # semi-implicit Euler, the plant's step
        vs = vs + h * np.linalg.solve(M, tau)
        qs = qs + h * vs
    Phi = period_map(M, K, D, dt, (substeps + 1) / (2 * substeps))
    np.testing.assert_allclose(Phi @ np.concatenate([q, v]), np.concatenate([qs, vs]),
                               rtol=1e-12, atol=1e-15)
    assert spectral_radius(Phi) < 1.0


def test_the_phantom_step_limit_is_where_the_simulation_diverges():
    """The gain margin the check reports on the PHANToM (×11.8 Table I's impedance) brackets
    the scale at which the figure-eight diverges (measured: runs at ×11.5, diverges at
    ×12.2, 1 s); here: the check accepts ×11.5 and refuses ×12.2."""
    base = {"sim": {"duration": 0.1}}
    found = {f.check: f for f in build(parse_config(base)).checks.findings}
    assert 11.5 < found["plant step"].ratio < 12.2
    for scale, ok in ((11.5, True), (12.2, False)):
        cfg = parse_config({**base, "controller": {"stiffness": 7.5 * scale,
                                                   "damping": 2 * np.sqrt(7.5) * scale}})
        if ok:
            build(cfg)
        else:
            with pytest.raises(GainError):
                build(cfg)


def test_every_observer_is_checked_at_the_control_period():
    with pytest.raises(GainError, match="observers: ndob: Y: explicit Euler is unstable"):
        build(parse_config({"observers": [{"name": "ndob", "params": {"Y": 10.0}}],
                            "sim": {"duration": 0.1}}))
    with pytest.raises(GainError, match="observers: gmo: K_O: form A"):
        build(parse_config({"observers": [{"name": "gmo", "params": {"K_O": 3000.0,
                                                                      "form": "A"}}],
                            "compensation": {"source": "none"}, "sim": {"duration": 0.1}}))
    built = build(parse_config({"observers": ["ndob", "gmo", "eso", "dkf", "smo"],
                                "sim": {"duration": 0.1}}))
    ratio = {f.check: f.ratio for f in built.checks.findings}
    assert ratio["observer ndob"] == pytest.approx(2.0 / (95.8 * 1e-3))  # Table I: L·dt
    assert ratio["observer gmo"] == ratio["observer eso"] == float("inf")  # exact forms


def test_a_joint_reference_outside_the_limits_is_refused(phantom):
    lo, hi = phantom.q_lower, phantom.q_upper
    target = 0.5 * (lo + hi)
    target[1] = hi[1] + 0.1  # [rad] past joint 2's upper limit
    sim = SimpleNamespace(plant=phantom, settings=SimSettings(duration=0.5),
                          trajectory=JointSetPoint(target))
    with pytest.raises(ConfigError, match="joint 2 reaches .* rad at t = 0.00 s, outside"):
        reference_finding(sim, np.zeros((1, 3)))
    inside = SimpleNamespace(plant=phantom, settings=SimSettings(duration=0.5),
                             trajectory=JointSetPoint(0.5 * (lo + hi)))
    assert reference_finding(inside, np.zeros((1, 3))).level == "ok"


def test_a_task_reference_out_of_reach_is_a_warning():
    far = build(parse_config({"trajectory": {"type": "setpoint", "offset": [0.0, 0.0, 1.0]},
                              "sim": {"duration": 0.1}}))
    assert any("reachable workspace" in w and " mm away" in w for w in far.warnings)
    near = build(parse_config({"trajectory": {"type": "setpoint", "offset": [0.0, 0.0, 0.01]},
                               "sim": {"duration": 0.1}}))
    assert near.warnings == []


def test_a_divergence_reports_the_check_closest_to_failing():
    report = PreflightReport((Finding("start posture", "ok", 50.0, "σ fine"),
                              Finding("plant step", "ok", 1.2, "margin thin")))
    assert report.closest().check == "plant step"
    cfg = parse_config({"sim": {"duration": 0.5, "engine": "numpy"},
                        "compensation": {"source": "none"},
                        "disturbances": [{"type": "joint_torque", "torque": [50, 50, 50]}]})
    built = build(cfg)
    with pytest.raises(DivergenceError, match="far past its limits") as info:
        built.simulation.run(built.q0, built.v0)
    closest = built.checks.closest()
    assert info.value.note is not None and closest.message in info.value.note
    assert f"t = {info.value.t:.3f} s; the check closest to failing" in str(info.value)
