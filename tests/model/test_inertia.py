"""A CAD inertia that is not physically consistent: warn, project or refuse (robot.inertia)."""

from __future__ import annotations

import functools
import warnings

import numpy as np
import pinocchio as pin
import pytest

from phantom_ctrl.errors import ModelError, ModelWarning
from phantom_ctrl.model.inertia import inertia_problem, nearest_consistent
from phantom_ctrl.model.loading import load_robot

MOMENTS = "0.00191, 0.00846, 0.0106 kg·m²"


def _random_consistent(rng, n):
    """Rotational inertias from random point masses (consistent by construction)."""
    out = []
    for _ in range(n):
        r, m = rng.normal(0, 0.05, (6, 3)), rng.uniform(0.1, 1.0, 6)
        sigma = (m[:, None, None] * r[:, :, None] * r[:, None, :]).sum(0)
        out.append(np.trace(sigma) * np.eye(3) - sigma)
    return out


def test_the_projection_is_consistent_and_nearer_than_any_consistent_inertia(urdfs):
    rng = np.random.default_rng(0)
    bad = [urdfs._rotated(urdfs.BAD_MOMENTS, 0.3), np.diag([1e-4, 1e-4, 1.0]),
           np.diag([-1e-3, 5e-3, 5e-3]), urdfs._rotated([0.002, 0.003, 0.009], 1.1)]
    candidates = _random_consistent(rng, 400)
    for I_bad in bad:
        assert inertia_problem(I_bad) is not None
        I_new = nearest_consistent(I_bad)
        assert inertia_problem(I_new) is None
        np.testing.assert_allclose(I_new, I_new.T, atol=1e-18)
        # the principal axes are kept: I_new commutes with I_bad
        np.testing.assert_allclose(I_new @ I_bad, I_bad @ I_new, atol=1e-9 * np.abs(I_bad).max())
        step = np.linalg.norm(I_new - I_bad)
        scale = np.linalg.norm(I_bad)
        assert all(step <= np.linalg.norm(c * scale / np.linalg.norm(c) - I_bad) + 1e-12
                   for c in candidates)
    good = candidates[0]
    np.testing.assert_array_equal(nearest_consistent(good), good)


def test_warn_names_the_link_and_simulates_the_inertia_as_given(mobile_manipulator_urdf, urdfs):
    with pytest.warns(ModelWarning, match=rf"'arm_1_link'.*{MOMENTS}.*triangle.*as given"):
        robot = load_robot(mobile_manipulator_urdf, joints=urdfs.ARM_JOINTS)
    assert len(robot.load_warnings) == 1 and "robot.inertia: warn" in robot.load_warnings[0]
    full = pin.buildModelFromUrdf(mobile_manipulator_urdf)
    mine = robot.pin_model.inertias[robot.pin_model.getJointId("arm_1_joint")]
    np.testing.assert_array_equal(mine.inertia, full.inertias[full.getJointId("arm_1_joint")]
                                  .inertia)
    assert np.all(np.linalg.eigvalsh(robot.mass_matrix(np.full(8, 0.3))) > 0)


def test_project_reports_the_change_and_leaves_every_body_consistent(mobile_manipulator_urdf,
                                                                     urdfs):
    with pytest.warns(ModelWarning, match=r"'arm_1_link'.*projected.*0\.00199, 0\.00854, "
                                          r"0\.0105 kg·m² \(changed by 0\.000133 kg·m²"):
        robot = load_robot(mobile_manipulator_urdf, joints=urdfs.ARM_JOINTS, inertia="project")
    m = robot.pin_model
    assert all(inertia_problem(m.inertias[j].inertia) is None for j in range(1, m.njoints))
    full = pin.buildModelFromUrdf(mobile_manipulator_urdf)
    j = full.getJointId("arm_1_joint")
    body = m.inertias[m.getJointId("arm_1_joint")]
    assert body.mass == full.inertias[j].mass  # mass and centre of mass are kept
    np.testing.assert_array_equal(body.lever, full.inertias[j].lever)


def test_strict_refuses_the_file_as_before(mobile_manipulator_urdf, urdfs):
    with pytest.raises(ModelError, match=rf"mobile_manipulator.urdf: link 'arm_1_link': "
                                         rf"principal moments {MOMENTS} break the triangle"):
        load_robot(mobile_manipulator_urdf, joints=urdfs.ARM_JOINTS, inertia="strict")


def test_a_body_that_does_not_move_is_not_reviewed(mobile_manipulator_urdf):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no warning: arm_1_link is locked to the world
        robot = load_robot(mobile_manipulator_urdf, joints=["head_1_joint", "head_2_joint"],
                           locked={"torso_lift_joint": 0.1}, inertia="strict")
    assert robot.load_warnings == ()


@functools.cache
def _reference(name):
    """Pinocchio's own model of a robot (the Panda's fingers locked at 0), and its G."""
    if name == "phantom":
        from phantom_ctrl.model.coupling import apply_armature, build_coupling, parse_coupling
        from phantom_ctrl.model.loading import PHANTOM_URDF

        model = pin.buildModelFromUrdf(str(PHANTOM_URDF))
        coupling = build_coupling(model, parse_coupling(PHANTOM_URDF))
        apply_armature(model, coupling.armature)
        return model, np.asarray(coupling.G)
    from phantom_ctrl.model.loading import _parsed_named  # example-robot-data's, parsed once

    model = pin.Model(_parsed_named(name)[0])
    if name == "panda":
        fingers = [model.getJointId(f"panda_finger_joint{i}") for i in (1, 2)]
        model = pin.buildReducedModel(model, fingers, pin.neutral(model))
    return model, np.eye(model.nv)


@pytest.mark.parametrize("inertia", ["warn", "project", "strict"])
@pytest.mark.parametrize("name", ["phantom", "ur5", "panda"])
def test_the_phantom_ur5_and_panda_are_unchanged(name, inertia):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        robot = load_robot(name, inertia=inertia)
    model, G = _reference(name)
    data = model.createData()
    assert robot.load_warnings == ()
    for q in np.random.default_rng(0).uniform(-1, 1, (3, robot.nv)):
        M = pin.crba(model, data, G @ q)
        M = np.triu(M) + np.triu(M, 1).T
        np.testing.assert_allclose(robot.mass_matrix(q), G.T @ M @ G, rtol=0, atol=1e-14)
        g = pin.computeGeneralizedGravity(model, data, G @ q)
        np.testing.assert_allclose(robot.gravity(q), G.T @ g, rtol=0, atol=1e-12)
