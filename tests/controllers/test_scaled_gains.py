"""Gains that scale to the robot: the closed loop at q0 has the asked frequency and damping."""

from __future__ import annotations

import numpy as np
import pytest

from phantom_ctrl.controllers.impedance import ImpedanceCfg, _impedance
from phantom_ctrl.controllers.scaled_gains import (
    StartInertia,
    null_space_damping,
    null_space_gains,
    task_gains,
)
from phantom_ctrl.errors import GainError


@pytest.fixture()
def start():
    rng = np.random.default_rng(1)
    A = rng.normal(size=(6, 6))
    M = A @ A.T + 0.5 * np.eye(6)
    return StartInertia(M=M, M_hat=M, J=rng.normal(size=(3, 6)) * 0.3)


def test_the_task_loop_at_q0_has_the_natural_frequency_and_damping_ratio(start):
    K, D = task_gains(start, 12.0, 0.7)
    # with M̂ = M the task error obeys Λ ë + D ė + K e = 0: every mode at ω_n, ζ
    lam = start.task_inertia
    np.testing.assert_allclose(lam, np.linalg.inv(start.J @ np.linalg.solve(start.M,
                                                                            start.J.T)))
    np.testing.assert_allclose(np.linalg.eigvals(np.linalg.solve(lam, K)), 144.0, rtol=1e-9)
    np.testing.assert_allclose(np.linalg.eigvals(np.linalg.solve(lam, D)), 2 * 0.7 * 12.0,
                               rtol=1e-9)


def test_null_space_gains_use_each_joints_inertia_with_the_others_free(start):
    K, D = null_space_gains(start, 10.0, 1.0)
    m = 1.0 / np.diag(np.linalg.inv(start.M))
    np.testing.assert_allclose(K, 100.0 * m)
    np.testing.assert_allclose(D, 20.0 * m)
    assert np.all(m <= np.diag(start.M) + 1e-12)  # never above the locked-joints inertia


def test_the_projector_damping_is_the_controllers_for_an_isotropic_inertia(start):
    iso = StartInertia(M=2.0 * np.eye(6), M_hat=2.0 * np.eye(6), J=start.J)
    assert null_space_damping(1e-2, iso) == pytest.approx(1e-2, rel=1e-15)
    assert null_space_damping(1e-2, start) < 1e-2  # a spread of inertias: smaller λ


def test_a_section_without_stiffness_derives_it_and_needs_the_robot(start):
    cfg = ImpedanceCfg(natural_frequency=5.0)  # names ω_n, not K: K is derived
    assert cfg.stiffness is None
    ctrl = _impedance(cfg, np.zeros(6), start=start)
    np.testing.assert_allclose(ctrl.K, 25.0 * start.task_inertia)
    assert ImpedanceCfg().stiffness == 7.5  # Table I stays the section's own default
    with pytest.raises(GainError, match="start posture"):
        _impedance(cfg, np.zeros(6))
