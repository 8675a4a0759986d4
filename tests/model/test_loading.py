"""load_phantom against the published closed form, and load_robot's specs and errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from phantom_ctrl.errors import FrameNotFound, ModelError
from phantom_ctrl.model import load_phantom, load_robot
from phantom_ctrl.model.loading import PHANTOM_URDF

# Cavusoglu parameters, docs/phantom-model.md §3 (typed in independently of the URDF).
MA, MC, MBE, MDF = 0.0202, 0.0249, 0.2359, 0.1906
IA = (0.4864e-4, 0.001843e-4, 0.4864e-4)
IC = (0.959e-4, 0.959e-4, 0.0051e-4)
IBE = (11.09e-4, 10.06e-4, 0.591e-4)
IDF = (7.11e-4, 0.629e-4, 6.246e-4)
IBASEYY = 11.87e-4
L1, L2, L3, L5, L6 = 0.215, 0.170, 0.0325, -0.0368, 0.0527
G0 = 9.81

A0 = (
    4 * (IA[1] + IA[2] + IBE[1] + IBE[2] + IC[1] + IC[2] + IDF[1] + IDF[2])
    + 8 * IBASEYY
    + (4 * L1**2 + L2**2) * MA
    + (L1**2 + 4 * L3**2) * MC
) / 8
A2 = (4 * (IBE[1] - IBE[2] + IC[1] - IC[2]) + L1**2 * (4 * MA + MC)) / 8
A3 = (4 * (IA[1] - IA[2] + IDF[1] - IDF[2]) - L2**2 * MA - 4 * L3**2 * MC) / 8
K = L1 * (L2 * MA + L3 * MC)


def closed_form_M(t: np.ndarray) -> np.ndarray:
    _, t2, t3 = t
    M = np.zeros((3, 3))
    M[0, 0] = A0 + A2 * np.cos(2 * t2) + A3 * np.cos(2 * t3) + K * np.cos(t2) * np.sin(t3)
    M[1, 1] = IBE[0] + IC[0] + L1**2 * MA + L1**2 * MC / 4
    M[1, 2] = M[2, 1] = -(K / 2) * np.sin(t2 - t3)
    M[2, 2] = IA[0] + IDF[0] + L2**2 * MA / 4 + L3**2 * MC
    return M


def closed_form_C(t: np.ndarray, td: np.ndarray) -> np.ndarray:
    _, t2, t3 = t
    d1, d2, d3 = td
    X2, X3 = 8 * A2, -8 * A3
    a = X2 * np.sin(2 * t2) + 4 * K * np.sin(t2) * np.sin(t3)
    b = 4 * K * np.cos(t2) * np.cos(t3) + X3 * np.sin(2 * t3)
    C = np.zeros((3, 3))
    C[0, 0] = -a * d2 / 8 + b * d3 / 8
    C[0, 1], C[0, 2] = -a * d1 / 8, b * d1 / 8
    C[1, 0], C[2, 0] = -C[0, 1], -C[0, 2]
    C[1, 2] = (K / 2) * np.cos(t2 - t3) * d3
    C[2, 1] = -(K / 2) * np.cos(t2 - t3) * d2
    return C


def closed_form_g(t: np.ndarray) -> np.ndarray:
    _, t2, t3 = t
    n2 = (G0 / 2) * (2 * L1 * MA + 2 * L5 * MBE + L1 * MC) * np.cos(t2)
    n3 = (G0 / 2) * (L2 * MA + 2 * L3 * MC - 2 * L6 * MDF) * np.sin(t3)
    return np.array([0.0, n2, n3])


def closed_form_fk(t: np.ndarray) -> np.ndarray:
    t1, t2, t3 = t
    r = L1 * np.cos(t2) + L2 * np.sin(t3)
    return np.array([np.sin(t1) * r, L2 - L2 * np.cos(t3) + L1 * np.sin(t2), -L1 + np.cos(t1) * r])


def closed_form_J(t: np.ndarray) -> np.ndarray:
    t1, t2, t3 = t
    r = L1 * np.cos(t2) + L2 * np.sin(t3)
    s1, c1 = np.sin(t1), np.cos(t1)
    return np.array(
        [
            [c1 * r, -L1 * s1 * np.sin(t2), L2 * s1 * np.cos(t3)],
            [0.0, L1 * np.cos(t2), L2 * np.sin(t3)],
            [-s1 * r, -L1 * c1 * np.sin(t2), L2 * c1 * np.cos(t3)],
        ]
    )


def assert_rel(actual: np.ndarray, expected: np.ndarray, rel: float = 1e-9) -> None:
    scale = max(np.abs(expected).max(), 1e-300)
    err = np.abs(actual - expected).max()
    assert err <= rel * scale, f"max error {err:.3e} > {rel:g} x {scale:.3e}"


@pytest.fixture(scope="module")
def phantom():
    return load_phantom()


@pytest.fixture(scope="module")
def samples():
    rng = np.random.default_rng(7)
    lo, hi = np.array([-1.5708, -1.07, -0.4]), np.array([1.5708, 1.97, 2.92])
    return rng.uniform(lo, hi, (250, 3)), rng.uniform(-10, 10, (250, 3))


@pytest.mark.parametrize("name", ["M", "Cv", "g", "x", "J"])
def test_phantom_matches_closed_form(phantom, samples, name):
    Q, V = samples
    terms = phantom.terms(Q, V)
    reference = {
        "M": lambda t, td: closed_form_M(t),
        "Cv": lambda t, td: closed_form_C(t, td) @ td,
        "g": lambda t, td: closed_form_g(t),
        "x": lambda t, td: closed_form_fk(t),
        "J": lambda t, td: closed_form_J(t),
    }[name]
    expected = np.array([reference(t, td) for t, td in zip(Q, V, strict=True)])
    assert_rel(getattr(terms, name), expected)


def test_phantom_coriolis_matrix_matches_closed_form(phantom, samples):
    Q, V = samples
    expected = np.array([closed_form_C(t, td) for t, td in zip(Q[:50], V[:50], strict=True)])
    assert_rel(phantom.coriolis_matrix(Q[:50], V[:50]), expected)


def test_phantom_preset_frames_and_names(phantom):
    assert phantom.ee_frame == "ee" and phantom.task_frame == "device"
    assert phantom.actuated_names == ("theta1", "theta2", "theta3")
    np.testing.assert_allclose(phantom.fk(np.zeros(3)), 0.0, atol=1e-15)
    np.testing.assert_array_equal(phantom.q_lower, [-1.5708, -1.07, -0.4])
    np.testing.assert_array_equal(phantom.q_upper, [1.5708, 1.97, 2.92])
    np.testing.assert_array_equal(phantom.effort_limit, [0.38, 0.32, 0.32])


def test_load_robot_phantom_path_gets_coupling_and_armature(phantom):
    robot = load_robot(PHANTOM_URDF)
    np.testing.assert_array_equal(robot.G, phantom.G)
    np.testing.assert_array_equal(robot.pin_model.armature, phantom.pin_model.armature)
    assert robot.ee_frame == "ee"  # default rule: last frame of the deepest joint
    assert robot.pin_model.armature.max() > 0


@pytest.mark.parametrize(
    ("name", "nv", "ee"), [("ur5", 6, "tool0"), ("panda", 7, "panda_hand_tcp")]
)
def test_load_named_robot(name, nv, ee):
    robot = load_robot(name)
    assert robot.nv == nv and robot.ee_frame == ee
    np.testing.assert_array_equal(robot.G, np.eye(nv))
    assert robot.urdf_path is not None and Path(robot.urdf_path).is_file()


def test_continuous_joints_are_supported():
    cont, plain = load_robot("double_pendulum_continuous"), load_robot("double_pendulum")
    q = np.array([0.4, -1.1])
    np.testing.assert_allclose(cont.gravity(q), plain.gravity(q), atol=1e-12)
    np.testing.assert_allclose(cont.mass_matrix(q), plain.mass_matrix(q), atol=1e-12)
    assert np.all(np.isinf(cont.q_lower))


def test_urdf_without_coupling_is_serial(tmp_path):
    path = tmp_path / "two_link.urdf"
    path.write_text(_two_link_urdf())
    robot = load_robot(str(path))
    np.testing.assert_array_equal(robot.G, np.eye(2))
    assert robot.actuated_names == ("j1", "j2") and robot.ee_frame == "tip"
    np.testing.assert_allclose(robot.fk(np.zeros(2)), [0.0, 0.0, 0.5], atol=1e-15)


def test_missing_urdf_raises(tmp_path):
    with pytest.raises(ModelError, match="URDF file not found"):
        load_robot(tmp_path / "nope.urdf")


def test_malformed_xml_names_the_file(tmp_path):
    path = tmp_path / "broken.urdf"
    path.write_text("<robot name='x'><link name='a'></robot")
    with pytest.raises(ModelError, match="broken.urdf"):
        load_robot(path)


def test_unparsable_urdf_names_the_file(tmp_path):
    path = tmp_path / "dangling.urdf"
    text = _two_link_urdf().replace('<child link="l2"/>', '<child link="nowhere"/>')
    path.write_text(text)
    with pytest.raises(ModelError, match="dangling.urdf"):
        load_robot(path)


@pytest.mark.parametrize(
    ("element", "match"),
    [
        ('<actuated name="a"/><joint name="j1" coefficients="1"/>', "does not list"),
        ('<actuated name="a"/><joint name="j1" coefficients="1 0"/>', "expected 1"),
        (
            '<actuated name="a"/><actuated name="b"/>'
            '<joint name="j1" coefficients="1 1"/><joint name="j2" coefficients="2 2"/>',
            "full column rank",
        ),
        (
            '<actuated name="a"/><joint name="j1" coefficients="1"/>'
            '<joint name="j2" coefficients="1"/><joint name="j9" coefficients="1"/>',
            "unknown",
        ),
    ],
)
def test_bad_coupling_element_raises(tmp_path, element, match):
    path = tmp_path / "coupled.urdf"
    text = _two_link_urdf().replace(
        "</robot>", f"<phantom_ctrl_coupling>{element}</phantom_ctrl_coupling></robot>"
    )
    path.write_text(text)
    with pytest.raises(ModelError, match=match):
        load_robot(path)


def test_unknown_frame_lists_available():
    with pytest.raises(FrameNotFound) as info:
        load_robot("phantom", ee_frame="no_such_frame")
    assert info.value.frame == "no_such_frame"
    assert "ee" in info.value.available and "device" in str(info.value)


def test_unknown_robot_name_lists_known_names():
    with pytest.raises(ModelError, match="unknown robot 'robby'.*ur5"):
        load_robot("robby")


def _two_link_urdf() -> str:
    inertial = (
        '<inertial><mass value="1"/><origin xyz="0 0 0.125"/>'
        '<inertia ixx="0.01" iyy="0.01" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>'
    )
    return f"""<?xml version="1.0"?>
<robot name="two_link">
  <link name="base"/>
  <link name="l1">{inertial}</link>
  <link name="l2">{inertial}</link>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="5" velocity="2"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0.25"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="5" velocity="2"/></joint>
  <joint name="tip_fixed" type="fixed"><parent link="l2"/><child link="tip"/>
    <origin xyz="0 0 0.25"/></joint>
</robot>
"""
