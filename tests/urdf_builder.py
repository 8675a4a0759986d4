"""URDF text for the tests: links, joints, planar arms and a mobile manipulator.

One place that writes robots for the tests (``tests/conftest.py`` hands it out as the
``urdfs`` fixture). :func:`mobile_manipulator` has the features of a manufacturer's URDF of a
mobile manipulator (PAL's TIAGo): a base with two drive wheels and two caster wheels
(continuous joints), a prismatic torso lift, a 7-joint arm (the wrist roll continuous), a
2-joint head with a camera, a hand with a mimic ("virtual") finger joint, sensor frames, and a
CAD inertia on ``arm_1_link`` that breaks the triangle inequality (principal moments 0.00191,
0.00846, 0.0106 kg·m², as the TIAGo's published URDF has).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

#: The joints a controller of the mobile manipulator's arm acts on: the torso and the arm.
ARM_JOINTS = ("torso_lift_joint", *(f"arm_{i}_joint" for i in range(1, 8)))
#: Principal moments of the CAD inertia of ``arm_1_link`` [kg·m²] (I_a + I_b < I_c).
BAD_MOMENTS = (0.00191, 0.00846, 0.0106)


def _v(values: Sequence[float]) -> str:
    return " ".join(f"{float(x):.6g}" for x in values)


def inertial(mass: float, inertia: np.ndarray | Sequence[float],
             com: Sequence[float] = (0, 0, 0)) -> str:
    """An ``<inertial>``: mass [kg], inertia about the com [kg·m²] (3 diagonal or 3×3)."""
    m = np.diag(inertia) if np.ndim(inertia) == 1 else np.asarray(inertia, dtype=float)
    return (f'<inertial><origin xyz="{_v(com)}"/><mass value="{mass:.6g}"/>'
            f'<inertia ixx="{m[0, 0]:.6g}" iyy="{m[1, 1]:.6g}" izz="{m[2, 2]:.6g}" '
            f'ixy="{m[0, 1]:.6g}" ixz="{m[0, 2]:.6g}" iyz="{m[1, 2]:.6g}"/></inertial>')


def box(mass: float, size: Sequence[float], com: Sequence[float] = (0, 0, 0)) -> str:
    """The ``<inertial>`` of a solid box of ``size`` [m] (physically consistent)."""
    x, y, z = size
    return inertial(mass, [mass * (y * y + z * z) / 12, mass * (x * x + z * z) / 12,
                           mass * (x * x + y * y) / 12], com)


def link(name: str, body: str = "") -> str:
    """A ``<link>`` with an optional ``<inertial>`` (:func:`inertial`, :func:`box`)."""
    return f'<link name="{name}">{body}</link>'


def joint(name: str, kind: str, parent: str, child: str, xyz: Sequence[float] = (0, 0, 0),
          axis: Sequence[float] = (0, 0, 1), limit: tuple[float, float] | None = None,
          effort: float = 10.0, velocity: float = 2.0, rpy: Sequence[float] = (0, 0, 0),
          mimic: tuple[str, float, float] | None = None) -> str:
    """A ``<joint>``; ``limit`` (lower, upper) [rad] or [m]; ``mimic`` (leader, multiplier,
    offset)."""
    parts = [f'<parent link="{parent}"/><child link="{child}"/>',
             f'<origin xyz="{_v(xyz)}" rpy="{_v(rpy)}"/>']
    if kind != "fixed":
        parts.append(f'<axis xyz="{_v(axis)}"/>')
        lo, hi = limit if limit is not None else (0.0, 0.0)
        parts.append(f'<limit lower="{lo:.6g}" upper="{hi:.6g}" effort="{effort:.6g}" '
                     f'velocity="{velocity:.6g}"/>')
    if mimic is not None:
        parts.append(f'<mimic joint="{mimic[0]}" multiplier="{mimic[1]:.6g}" '
                     f'offset="{mimic[2]:.6g}"/>')
    return f'<joint name="{name}" type="{kind}">{"".join(parts)}</joint>'


def robot(name: str, parts: Sequence[str]) -> str:
    """A URDF document of links and joints."""
    body = "\n  ".join(parts)
    return f'<?xml version="1.0"?>\n<robot name="{name}">\n  {body}\n</robot>\n'


def planar_arm(name: str, bodies: Sequence[tuple[float, float, float, float]],
               joints: Sequence[tuple[float, float]], tip: float, limit: float = 3.0,
               links: Sequence[str] | None = None) -> str:
    """A planar chain of revolute joints about z along x, ending in a frame ``tip``.

    Args:
        name: The robot's name.
        bodies: Per link (mass [kg], com along x [m], I_xx, I_yy = I_zz [kg·m²]).
        joints: Per joint ``j1, j2, …`` (effort [N·m], offset along x from the previous
            joint [m]).
        tip: Offset of ``tip`` from the last joint [m].
        limit: Joint range ±limit [rad].
        links: The links' names (default ``l1, l2, …``).
    """
    parts, parent = [link("base")], "base"
    names = [f"l{i + 1}" for i in range(len(bodies))] if links is None else list(links)
    for i, ((mass, com, ixx, iyy), (effort, offset)) in enumerate(zip(bodies, joints,
                                                                        strict=True)):
        child = names[i]
        parts += [link(child, inertial(mass, [ixx, iyy, iyy], (com, 0, 0))),
                  joint(f"j{i + 1}", "revolute", parent, child, (offset, 0, 0),
                        limit=(-limit, limit), effort=effort, velocity=5.0)]
        parent = child
    parts += [link("tip"), joint("tip_joint", "fixed", parent, "tip", (tip, 0, 0))]
    return robot(name, parts)


def _rotated(moments: Sequence[float], angle: float) -> np.ndarray:
    """diag(moments) turned by ``angle`` [rad] about x then z (a CAD export's products)."""
    c, s = np.cos(angle), np.sin(angle)
    Rx = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    Rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    R = Rz @ Rx
    return R @ np.diag(moments) @ R.T


def _base() -> list[str]:
    parts = [link("base_footprint"), link("base_link", box(28.0, (0.54, 0.54, 0.25),
                                                             (0, 0, 0.05))),
             joint("base_footprint_joint", "fixed", "base_footprint", "base_link",
                   (0, 0, 0.0762)),
             link("base_laser_link"),
             joint("base_laser_joint", "fixed", "base_link", "base_laser_link", (0.202, 0, -0.004))]
    for side, y in (("right", -0.2022), ("left", 0.2022)):
        parts += [link(f"wheel_{side}_link", inertial(1.82, [0.00466, 0.00883, 0.00466])),
                  joint(f"wheel_{side}_joint", "continuous", "base_link", f"wheel_{side}_link",
                        (0, y, 0.0), axis=(0, 1, 0), effort=6.0, velocity=10.0)]
    for side, y in (("right", -0.1), ("left", 0.1)):
        name = f"caster_front_{side}"
        parts += [link(f"{name}_1_link", box(0.09, (0.03, 0.03, 0.05))),
                  link(f"{name}_2_link", inertial(0.09, [1.5e-5, 2.5e-5, 1.5e-5])),
                  joint(f"{name}_1_joint", "continuous", "base_link", f"{name}_1_link",
                        (0.195, y, -0.0335), effort=6.0, velocity=1.0),
                  joint(f"{name}_2_joint", "continuous", f"{name}_1_link", f"{name}_2_link",
                        (-0.016, 0, -0.04), axis=(0, 1, 0), effort=6.0, velocity=1.0)]
    return parts


def _torso_and_head() -> list[str]:
    return [
        link("torso_fixed_link", box(12.0, (0.2, 0.25, 0.5), (0, 0, 0.25))),
        joint("torso_fixed_joint", "fixed", "base_link", "torso_fixed_link", (-0.062, 0, 0.193)),
        link("torso_lift_link", box(5.4, (0.25, 0.3, 0.3), (-0.04, 0, -0.1))),
        joint("torso_lift_joint", "prismatic", "torso_fixed_link", "torso_lift_link",
              (0, 0, 0.597), limit=(0.0, 0.35), effort=2000.0, velocity=0.07),
        link("head_1_link", box(0.62, (0.08, 0.08, 0.1), (0, 0, 0.05))),
        joint("head_1_joint", "revolute", "torso_lift_link", "head_1_link", (0.182, 0, 0),
              limit=(-1.309, 1.309), effort=5.2, velocity=3.0),
        link("head_2_link", box(0.67, (0.12, 0.25, 0.1), (0.04, 0, 0.03))),
        joint("head_2_joint", "revolute", "head_1_link", "head_2_link", (0.005, 0, 0.098),
              axis=(0, 1, 0), limit=(-1.047, 0.785), effort=2.8, velocity=3.0),
        link("xtion_link"),
        joint("xtion_joint", "fixed", "head_2_link", "xtion_link", (0.066, 0.014, 0.068)),
    ]


# (name, parent, origin [m], axis, (lower, upper) [rad] or None (continuous), effort [N·m],
#  link mass [kg], link box [m], link com [m])
_ARM = (
    ("arm_1", "torso_lift_link", (0.155, 0.014, -0.151), (0, 0, 1), (0.0, 2.749), 39.0,
     1.56, None, (0.06, 0, 0)),
    ("arm_2", "arm_1_link", (0.125, 0.02, -0.03), (0, 1, 0), (-1.571, 1.091), 39.0,
     1.8, (0.1, 0.1, 0.1), (0.03, 0, 0)),
    ("arm_3", "arm_2_link", (0.09, 0, 0), (1, 0, 0), (-3.534, 1.571), 22.0,
     1.43, (0.22, 0.09, 0.09), (0.1, 0, 0)),
    ("arm_4", "arm_3_link", (0.22, 0, 0), (0, 1, 0), (-0.393, 2.356), 22.0,
     1.1, (0.16, 0.08, 0.08), (0.07, 0, 0)),
    ("arm_5", "arm_4_link", (0.16, 0, 0), (1, 0, 0), (-2.094, 2.094), 3.0,
     1.2, (0.15, 0.07, 0.07), (0.07, 0, 0)),
    ("arm_6", "arm_5_link", (0.15, 0, 0), (0, 1, 0), (-1.414, 1.414), 6.6,
     0.3, (0.05, 0.06, 0.06), (0.01, 0, 0)),
    ("arm_7", "arm_6_link", (0.0, 0, 0), (1, 0, 0), None, 6.6,
     0.25, (0.05, 0.05, 0.05), (0.02, 0, 0)),
)


def _arm() -> list[str]:
    parts = []
    for name, parent, xyz, axis, limit, effort, mass, size, com in _ARM:
        body = (inertial(mass, _rotated(BAD_MOMENTS, 0.3), com) if size is None
                else box(mass, size, com))
        kind = "continuous" if limit is None else "revolute"
        parts += [link(f"{name}_link", body),
                  joint(f"{name}_joint", kind, parent, f"{name}_link", xyz, axis, limit,
                        effort=effort, velocity=2.0)]
    parts += [link("arm_tool_link"),
              joint("arm_tool_joint", "fixed", "arm_7_link", "arm_tool_link", (0.046, 0, 0))]
    return parts


def _hand() -> list[str]:
    fingers = [link("hand_palm_link", box(0.35, (0.03, 0.08, 0.1), (0.04, 0, 0))),
               joint("hand_palm_joint", "fixed", "arm_tool_link", "hand_palm_link", (0.01, 0, 0))]
    for name, y in (("thumb", -0.03), ("index", 0.0), ("mrl", 0.025)):
        fingers += [link(f"hand_{name}_link", box(0.03, (0.04, 0.015, 0.015), (0.02, 0, 0))),
                    joint(f"hand_{name}_joint", "revolute", "hand_palm_link",
                          f"hand_{name}_link", (0.08, y, 0), (0, 0, 1), (0.0, 1.5),
                          effort=1.0, velocity=1.0)]
    # a "virtual" distal phalanx that follows the index: q = 0.8 q_index + 0.1 rad
    fingers += [link("hand_index_virtual_link", box(0.01, (0.03, 0.012, 0.012), (0.015, 0, 0))),
                joint("hand_index_virtual_joint", "revolute", "hand_index_link",
                      "hand_index_virtual_link", (0.04, 0, 0), (0, 0, 1), (0.0, 1.5),
                      effort=1.0, velocity=1.0, mimic=("hand_index_joint", 0.8, 0.1)),
                link("hand_grasping_frame"),
                joint("hand_grasping_fixed_joint", "fixed", "hand_palm_link",
                      "hand_grasping_frame", (0.1, 0, 0))]
    return fingers


def mobile_manipulator(name: str = "mobile_manipulator") -> str:
    """The URDF text of a TIAGo-like mobile manipulator (module docstring)."""
    return robot(name, [*_base(), *_torso_and_head(), *_arm(), *_hand()])
