"""Link contacts: exact lowering (true q, NumPy engine) vs the compiled reference lowering."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from phantom_ctrl.disturbances.collisions import lowering_error
from phantom_ctrl.errors import ConfigError
from phantom_ctrl.experiments.registry import parse_experiment
from phantom_ctrl.experiments.studies import collision_detection as cd
from phantom_ctrl.experiments.studies.collision_reaction import with_sections
from phantom_ctrl.sim.build import build
from phantom_ctrl.sim.run import simulate


def _cfg(lowering: str, engine: str):
    raw = yaml.safe_load((Path(cd.__file__).parents[2] / "configs" /
                          "collision_detection.yaml").read_text())
    _, base, params = parse_experiment(raw)
    coll = dict(cd._collisions(params), count=4, gap=[0.05, 0.1], duration=[0.1, 0.2],
                peak_force=[5.0], lowering=lowering)
    cfg = cd._free(params, base, 1, 7, 1.2, [coll])
    return with_sections(cfg, sim=dict(cfg.sim.model_dump(), engine=engine))


def test_exact_lowering_is_not_compiled():
    with pytest.raises(ConfigError, match="lowering"):
        simulate(_cfg("exact", "compiled"))


def test_reference_lowering_error_is_measured_and_exact_has_none():
    errors = {}
    for lowering, engine in (("exact", "auto"), ("reference", "auto")):
        cfg = _cfg(lowering, engine)
        coll = build(cfg).simulation.disturbances[0]
        log = simulate(cfg)
        assert np.abs(log["tau_ext"]).max() > 0.1  # contacts acted [N·m]
        errors[lowering] = lowering_error(coll, log.t, log["q"][:, 0], log["tau_ext"][:, 0])
    assert np.nanmax(errors["exact"]) < 1e-9  # the NumPy engine used J_site(q_true)
    # the reference configuration differs from the true one by the tracking error
    assert 1e-6 < np.nanmax(errors["reference"]) < 1.0


def test_surface_site_pushes_lie_in_the_cone_and_turn_with_the_link():
    """A site with a normal: directions within the cone about −n, in the frame's axes."""
    import pinocchio as pin

    from phantom_ctrl.disturbances.collisions import Collisions, ContactSite, site_jacobian
    from phantom_ctrl.model.loading import load_robot

    robot = load_robot("panda", ee_frame="panda_hand_tcp")
    n = np.array([0.0, 0.6, 0.8])
    site = ContactSite("panda_link5", (0.0, 0.05, -0.1), tuple(n))
    contacts = Collisions.schedule(1, 200, 0.0, (0.1, 0.2), (0.05, 0.1), [5.0], "half_sine",
                                   np.random.default_rng(0), [n], push_cone_deg=30.0)
    u = np.array([c.direction for c in contacts])
    np.testing.assert_allclose(np.linalg.norm(u, axis=1), 1.0)
    assert (u @ -n).min() >= np.cos(np.radians(30.0)) - 1e-12
    assert (u @ -n).min() < np.cos(np.radians(20.0))  # the cone is filled, not just −n
    # τ = J_frameᵀ u = J_taskᵀ (R u), R the frame's rotation at q
    q = np.array([0.1, -0.7, 0.1, -2.2, 0.1, 1.5, 0.7])
    m, d = robot.pin_model, robot.pin_model.createData()
    pin.framesForwardKinematics(m, d, q)
    R = d.oMf[m.getFrameId("panda_link5")].rotation
    coll = Collisions(robot, [site], contacts[:1])
    c = contacts[0]
    t = c.t0 + 0.5 * c.duration
    tau = coll.torque_at(t, q[None])[0]
    J = site_jacobian(robot, q, site)[0]
    np.testing.assert_allclose(tau, J.T @ (R @ (c.peak_N * np.asarray(c.direction))), atol=1e-9)


def test_sites_without_normals_keep_their_draw():
    """Adding the surface-site option leaves the sphere draw of plain sites unchanged."""
    from phantom_ctrl.disturbances.collisions import Collisions

    a = Collisions.schedule(3, 20, 0.0, (0.1, 0.2), (0.05, 0.1), [1.0, 2.0], "mixed",
                            np.random.default_rng(4))
    b = Collisions.schedule(3, 20, 0.0, (0.1, 0.2), (0.05, 0.1), [1.0, 2.0], "mixed",
                            np.random.default_rng(4), [None, None, None], 45.0)
    assert a == b
