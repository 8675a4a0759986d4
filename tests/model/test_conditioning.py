"""Conditioning of the position task: the task rank and the weakest singular value."""

from __future__ import annotations

import numpy as np

from phantom_ctrl.model.conditioning import task_rank, weakest_singular_value
from phantom_ctrl.model.loading import load_robot

PLANAR_3R = """<?xml version="1.0"?>
<robot name="planar_3r">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0.1 0 0"/><mass value="1.0"/>
    <inertia ixx="0.001" iyy="0.004" izz="0.004" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.1 0 0"/><mass value="0.8"/>
    <inertia ixx="0.001" iyy="0.003" izz="0.003" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l3"><inertial><origin xyz="0.05 0 0"/><mass value="0.3"/>
    <inertia ixx="0.0005" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="20" velocity="5"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.2 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="20" velocity="5"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.2 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="5"/></joint>
  <joint name="tip_joint" type="fixed"><parent link="l3"/><child link="tip"/>
    <origin xyz="0.1 0 0"/></joint>
</robot>
"""


def test_a_planar_arm_is_judged_on_the_directions_it_has(tmp_path):
    path = tmp_path / "planar_3r.urdf"
    path.write_text(PLANAR_3R)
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
