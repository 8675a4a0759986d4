"""Physical-consistency checks of an identified model (numpy only, no solver).

A body's standard parameters π = [m, h, I] (Pinocchio's ``toDynamicParameters`` order, h = m·c,
I about the joint-frame origin) are physically consistent when its 4×4 pseudo-inertia

    J = [[Σ, h], [hᵀ, m]],   Σ = ½ tr(I) 1₃ − I,

is positive definite (Wensing, Kim, Slotine 2017, Eq. (11)): a positive mass whose rotational
inertia about the COM has positive principal moments satisfying the strict triangle inequality
I_a + I_b > I_c. Both are checked here, independently of how the parameters were found. For base
parameters alone (which do not fix the standard ones), the check that matters for control:
M(θ) symmetric positive definite over random configurations.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from phantom_ctrl.model.coupling import movable_joint_names
from phantom_ctrl.model.identified import INERTIAL_FIELDS
from phantom_ctrl.model.robot import RobotModel

__all__ = [
    "BodyCheck",
    "ConsistencyReport",
    "body_check",
    "check_consistency",
    "check_parameters",
    "pseudo_inertia",
]


def pseudo_inertia(pi: np.ndarray) -> np.ndarray:
    """Pseudo-inertia J of one body from its 10 standard parameters (linear in them).

    Args:
        pi: ``[m, mx, my, mz, ixx, ixy, iyy, ixz, iyz, izz]`` [kg, kg·m, kg·m²], inertia about
            the joint-frame origin.

    Returns:
        J, shape (4, 4): Σ = ½ tr(I) 1₃ − I [kg·m²], h [kg·m], m [kg].
    """
    m, hx, hy, hz, ixx, ixy, iyy, ixz, iyz, izz = np.asarray(pi, dtype=float)
    inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    J = np.empty((4, 4))
    J[:3, :3] = 0.5 * np.trace(inertia) * np.eye(3) - inertia
    J[:3, 3] = J[3, :3] = (hx, hy, hz)
    J[3, 3] = m
    return J


@dataclass(frozen=True)
class BodyCheck:
    """Consistency of one body's standard parameters.

    Attributes:
        joint: Tree joint moving the body.
        mass: Mass [kg].
        min_inertia: Smallest principal moment about the COM [kg·m²] (NaN if mass ≤ 0).
        triangle_margin: min over axes of I_a + I_b − I_c about the COM [kg·m²] (NaN if
            mass ≤ 0).
        pseudo_inertia_min_eig: Smallest eigenvalue of J with lengths in metres [kg].
    """

    joint: str
    mass: float
    min_inertia: float
    triangle_margin: float
    pseudo_inertia_min_eig: float = float("nan")

    @property
    def consistent(self) -> bool:
        """J ≻ 0 and, checked separately, m > 0 and the strict triangle inequality."""
        return self.mass > 0 and self.pseudo_inertia_min_eig > 0 and self.triangle_margin > 0

    @property
    def realisable(self) -> bool:
        """J ⪰ 0 up to round-off: a possibly degenerate body (a rod, a lamina, a point mass)."""
        tol = 1e-12 * max(abs(self.mass), 1.0)
        return self.mass > 0 and self.pseudo_inertia_min_eig > -tol and self.triangle_margin > -tol


def body_check(joint: str, pi: np.ndarray) -> BodyCheck:
    """Check one body's 10 standard parameters (see :func:`pseudo_inertia` for the order)."""
    pi = np.asarray(pi, dtype=float)
    m, h = float(pi[0]), pi[1:4]
    j_min = float(np.linalg.eigvalsh(pseudo_inertia(pi)).min())
    if not m > 0:
        return BodyCheck(joint, m, float("nan"), float("nan"), j_min)
    inertia = pseudo_inertia(pi)[:3, :3]
    inertia = np.trace(inertia) * np.eye(3) - inertia  # back to I about the origin
    about_com = inertia - (h @ h * np.eye(3) - np.outer(h, h)) / m  # parallel-axis theorem
    moments = np.linalg.eigvalsh(about_com)
    return BodyCheck(
        joint=joint,
        mass=m,
        min_inertia=float(moments.min()),
        triangle_margin=float(np.min(moments.sum() - 2 * moments)),
        pseudo_inertia_min_eig=j_min,
    )


def check_parameters(
    robot: RobotModel, names: Sequence[str], values: np.ndarray
) -> tuple[BodyCheck, ...]:
    """Check every body of ``robot`` with the named standard parameters set to ``values``.

    Parameters not named keep the robot's nominal values; armature and friction entries are
    ignored. No Pinocchio model is built, so a non-positive mass is reported, not raised.
    """
    m = robot.pin_model
    values = np.asarray(values, dtype=float)
    out = []
    for joint in movable_joint_names(m):
        pi = np.array(m.inertias[m.getJointId(joint)].toDynamicParameters())
        for f, field in enumerate(INERTIAL_FIELDS):
            key = f"{joint}.{field}"
            if key in names:
                pi[f] = values[list(names).index(key)]
        out.append(body_check(joint, pi))
    return tuple(out)


@dataclass(frozen=True)
class ConsistencyReport:
    """Result of :func:`check_consistency`.

    Attributes:
        min_mass_eigenvalue: Smallest eigenvalue of M(θ) over the sampled configurations
            [kg·m²].
        bodies: Per-body checks of the standard parameters written into the model.
    """

    min_mass_eigenvalue: float
    bodies: tuple[BodyCheck, ...]

    @property
    def mass_matrix_positive_definite(self) -> bool:
        """M(θ) > 0 at every sampled configuration."""
        return self.min_mass_eigenvalue > 0

    @property
    def physically_consistent(self) -> bool:
        """Every body strictly consistent, J ≻ 0 (negligible-mass bodies included)."""
        return all(b.consistent for b in self.bodies)

    @property
    def realisable(self) -> bool:
        """Every body semidefinite-consistent, J ⪰ 0 up to round-off."""
        return all(b.realisable for b in self.bodies)


def check_consistency(robot: RobotModel, n_configs: int = 200, seed: int = 0) -> ConsistencyReport:
    """Check the identified model's M(θ) over random configurations and its bodies.

    Args:
        robot: The (identified) robot model.
        n_configs: Random configurations within the joint range (±π where unlimited).
        seed: Seed of the configurations.
    """
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(robot.q_lower), robot.q_lower, -np.pi)
    hi = np.where(np.isfinite(robot.q_upper), robot.q_upper, np.pi)
    M = robot.mass_matrix(rng.uniform(lo, hi, (n_configs, robot.nv)))
    m = robot.pin_model
    bodies = tuple(
        body_check(m.names[j], m.inertias[j].toDynamicParameters()) for j in range(1, m.njoints)
    )
    return ConsistencyReport(float(np.linalg.eigvalsh(M).min()), bodies)
