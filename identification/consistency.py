"""Physical-consistency checks of an identified model.

For standard parameters: every body has a positive mass, a positive-definite rotational
inertia about its COM, and principal moments that satisfy the triangle inequality
(I_a + I_b ≥ I_c). For base parameters alone (which do not fix the standard ones), the check
that matters for control: M(θ) symmetric positive definite over random configurations.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from phantom_ctrl.model.robot import RobotModel

__all__ = ["BodyCheck", "ConsistencyReport", "check_consistency"]


@dataclass(frozen=True)
class BodyCheck:
    """Consistency of one body's standard parameters.

    Attributes:
        joint: Tree joint moving the body.
        mass: Mass [kg].
        min_inertia: Smallest principal moment about the COM [kg·m²].
        triangle_margin: min over axes of I_a + I_b − I_c [kg·m²] (≥ 0 when realisable).
    """

    joint: str
    mass: float
    min_inertia: float
    triangle_margin: float

    @property
    def consistent(self) -> bool:
        """Positive mass, positive-definite inertia and the triangle inequality."""
        tol = 1e-12
        return self.mass > 0 and self.min_inertia > -tol and self.triangle_margin >= -tol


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
        """Every body consistent (negligible-mass bodies included)."""
        return all(b.consistent for b in self.bodies)


def _body(joint: str, inertia) -> BodyCheck:
    moments = np.linalg.eigvalsh(np.array(inertia.inertia))
    total = moments.sum()
    return BodyCheck(
        joint=joint,
        mass=float(inertia.mass),
        min_inertia=float(moments.min()),
        triangle_margin=float(np.min(total - 2 * moments)),
    )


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
    bodies = tuple(_body(m.names[j], m.inertias[j]) for j in range(1, m.njoints))
    return ConsistencyReport(float(np.linalg.eigvalsh(M).min()), bodies)
