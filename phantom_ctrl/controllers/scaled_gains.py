"""Controller gains that scale to the robot: from its inertia at the start posture q0.

A config that gives no stiffness (``controller.stiffness: null``, the default on every robot
but the PHANToM, whose default is Table I's 7.5 N/m) gets the gains of a natural frequency ω_n
and a damping ratio ζ (``controller.natural_frequency``, default 10 rad/s, and
``controller.damping_ratio``, default 1) on the robot at q0:

* task impedance (Eq. (3)) and PD (Eq. (4)): K = ω_n² Λ(q0), D = 2ζω_n Λ(q0) [N/m, N·s/m],
  Λ = (J M⁻¹ Jᵀ)⁻¹ the end-effector's task inertia [kg] of the robot model (a pseudo-inverse
  for an arm that never moves along some direction). With M̂ = M the closed loop at q0 is then
  ë + 2ζω_n ė + ω_n² e = 0 along every task direction;
* null-space posture (``null_space: {stiffness: null, damping: null}``, the default on a
  redundant arm other than the PHANToM): K_null = ω_n² m(q0) [N·m/rad],
  D_null = 2ζω_n m(q0) [N·m·s/rad] per joint, with m_i = 1 / (M(q0)⁻¹)_ii [kg·m²] the joint's
  inertia when the other joints are free. (The UR5/Panda configs' hand-derived 100 and
  20 diag M are ω_n = 10 rad/s, ζ = 1 on the inertia with the other joints *locked*, M_ii ≥ m_i;
  where two joints are nearly coaxial — the xArm7's shoulder joints 1 and 3 at q2 = 0 — M_ii
  is the whole outer arm's while their difference moves one link, and diag M puts that mode
  at the discrete stability limit of 1 kHz.) The dynamically consistent projector is then
  regularised in the arm's own inertia scale: μ = λ² n / tr M̂(q0) [1/kg] (λ the controller's
  singular damping; :func:`null_space_damping`), so that a light wrist does not make μ, and
  the task force the posture term leaks, large.

Joint-space PD gains by the same rule would be K_p = ω_n² m(q0), D_p = 2ζω_n m(q0).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from phantom_ctrl.errors import GainError

__all__ = ["StartInertia", "DEFAULT_NATURAL_FREQUENCY", "DEFAULT_DAMPING_RATIO", "task_gains",
           "null_space_gains", "null_space_damping", "stiffness_from_frequency",
           "task_section_gains"]

#: ω_n of the derived gains [rad/s]: the UR5/Panda configs' 10 rad/s posture loop.
DEFAULT_NATURAL_FREQUENCY = 10.0
#: ζ of the derived gains [-] (critical damping).
DEFAULT_DAMPING_RATIO = 1.0


@dataclass(frozen=True)
class StartInertia:
    """The robot at its start posture q0: what derived gains are computed from.

    Attributes:
        M: The robot model's inertia M(q0), (n, n) [kg·m²].
        M_hat: The estimate model's M̂(q0), (n, n) [kg·m²].
        J: The end-effector position Jacobian at q0 in the task frame, (3, n) [m/rad].
    """

    M: np.ndarray
    M_hat: np.ndarray
    J: np.ndarray

    @property
    def task_inertia(self) -> np.ndarray:
        """Λ = (J M⁻¹ Jᵀ)⁻¹ (3, 3) [kg], a pseudo-inverse where J M⁻¹ Jᵀ is singular."""
        w, V = np.linalg.eigh(_sym(self.J @ np.linalg.solve(self.M, self.J.T)))
        keep = w > 1e-10 * max(float(w.max()), 0.0)
        inv_w = np.where(keep, 1.0 / np.where(keep, w, 1.0), 0.0)
        return _sym((V * inv_w) @ V.T)


def _sym(A: np.ndarray) -> np.ndarray:
    return 0.5 * (A + A.T)


def task_gains(start: StartInertia, natural_frequency: float,
               damping_ratio: float) -> tuple[np.ndarray, np.ndarray]:
    """K = ω_n² Λ(q0) [N/m] and D = 2ζω_n Λ(q0) [N·s/m], each (3, 3)."""
    lam = start.task_inertia
    w = float(natural_frequency)
    return w * w * lam, 2.0 * float(damping_ratio) * w * lam


def null_space_gains(start: StartInertia, natural_frequency: float,
                     damping_ratio: float) -> tuple[np.ndarray, np.ndarray]:
    """K_null = ω_n² m [N·m/rad] and D_null = 2ζω_n m [N·m·s/rad], m_i = 1/(M(q0)⁻¹)_ii, (n,)."""
    m = 1.0 / np.diag(np.linalg.inv(start.M))
    w = float(natural_frequency)
    return w * w * m, 2.0 * float(damping_ratio) * w * m


def null_space_damping(singular_damping: float, start: StartInertia) -> float:
    """The projector's λ [m] for which μ = λ² tr(M̂⁻¹)/n equals singular_damping² n / tr M̂.

    :class:`~phantom_ctrl.controllers.null_space.NullSpacePosture` regularises its dynamically
    consistent inverse with μ = λ² tr(M̂⁻¹)/n, a scale set by the lightest joint; this λ gives
    the scale of the mean joint inertia instead. Equal to ``singular_damping`` for M̂ ∝ I.
    """
    M = start.M_hat
    n = M.shape[0]
    return float(singular_damping) * n / float(np.sqrt(np.trace(M) * np.trace(np.linalg.inv(M))))


def stiffness_from_frequency(raw: object) -> object:
    """A controller section that names ω_n or ζ but no stiffness derives its stiffness.

    For a ``model_validator(mode="before")``: ``{natural_frequency: 20}`` reads as
    ``{natural_frequency: 20, stiffness: null}``, so ω_n is never silently ignored.
    """
    if isinstance(raw, dict) and "stiffness" not in raw and (
            "natural_frequency" in raw or "damping_ratio" in raw):
        return {**raw, "stiffness": None}
    return raw


def task_section_gains(cfg: Any, start: StartInertia | None) -> tuple[np.ndarray, Any]:
    """K_m, D_m of an impedance or PD section: as given, or derived at the start posture.

    Raises:
        GainError: A derived gain without the robot at hand (``start`` None).
    """
    if cfg.stiffness is not None:
        return np.asarray(cfg.stiffness), None if cfg.damping is None else np.asarray(cfg.damping)
    if start is None:
        raise GainError("controller.stiffness: null derives the gains from the robot at its "
                        "start posture; build from a config or give the stiffness")
    K, D = task_gains(start, cfg.natural_frequency, cfg.damping_ratio)
    return K, D if cfg.damping is None else np.asarray(cfg.damping)
