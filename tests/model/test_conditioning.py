"""Conditioning of the position task: the task rank and the weakest singular value."""

from __future__ import annotations

import numpy as np

from phantom_ctrl.model.conditioning import task_rank, weakest_singular_value
from phantom_ctrl.model.loading import load_robot

# the links' (mass [kg], com [m], I_xx, I_yy = I_zz [kg·m²]); the joints' (effort [N·m], offset [m])
PLANAR_3R = ((1.0, 0.1, 0.001, 0.004), (0.8, 0.1, 0.001, 0.003), (0.3, 0.05, 0.0005, 0.001))
PLANAR_3R_JOINTS = ((20.0, 0.0), (20.0, 0.2), (10.0, 0.2))


def test_a_planar_arm_is_judged_on_the_directions_it_has(tmp_path, urdfs):
    path = tmp_path / "planar_3r.urdf"
    path.write_text(urdfs.planar_arm("planar_3r", PLANAR_3R, PLANAR_3R_JOINTS, tip=0.1))
    planar = load_robot(str(path), ee_frame="tip")
    assert task_rank(planar) == 2  # it never leaves its plane
    bent = np.array([0.3, 0.8, 0.5])
    assert weakest_singular_value(planar, bent)[0] > 0.05  # σ_2, not the plane's σ_3 = 0
    assert weakest_singular_value(planar, np.zeros(3))[0] < 1e-12  # stretched: singular
    assert task_rank(load_robot("ur5")) == 3


def test_the_weakest_singular_value_is_the_jacobian_s():
    ur5 = load_robot("ur5")
    q = np.array([[0.0, -1.57, 1.57, -1.57, -1.57, 0.0], [0.1, -1.2, 1.0, -1.0, -1.5, 0.2]])
    sv = np.linalg.svd(ur5.jacobian(q), compute_uv=False)[:, -1]
    np.testing.assert_allclose(weakest_singular_value(ur5, q), sv, rtol=1e-12)
