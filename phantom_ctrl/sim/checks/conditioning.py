"""The start posture's conditioning for the task frame, against the controller's damping.

At a singular posture the position Jacobian J loses a direction: its smallest singular value
σ_min [m/rad] (σ_r for an arm that never moves along some direction,
:mod:`phantom_ctrl.model.conditioning`) goes to 0. The damped least-squares inverse
Jᵀ(JJᵀ + λ²I)⁻¹ passes the share σ²/(σ² + λ²) of a commanded motion along that direction, less
than 10 % for σ < λ/3; the exact inverse of a square J grows as 1/σ. So, with
λ_c = max(λ, :data:`~phantom_ctrl.sim.sanity.SINGULAR_SIGMA_M`) (λ the controller's
``singular_damping``; the floor covers the exact solve and the PD law):

* σ_min < λ_c / 3 is refused (a ConfigError naming σ_min and the remedy: another
  ``robot.q0``, the default start posture, or another ``robot.ee_frame``);
* σ_min < λ_c is a warning ("near-singular").
"""

from __future__ import annotations

from typing import Any

import numpy as np

from phantom_ctrl.model.conditioning import task_rank, weakest_singular_value
from phantom_ctrl.sim.checks.report import Finding

__all__ = ["start_conditioning", "controller_damping", "REFUSE_SHARE"]

#: σ_min below this share of λ_c is refused: the damped inverse passes < 10 % there.
REFUSE_SHARE = 1.0 / 3.0


def controller_damping(controller: Any, n: int) -> float:
    """λ [m] of a controller's (or its section's) J⁻¹: 0 for the exact solve and the PD law."""
    from phantom_ctrl.controllers.jacobian import singular_damping

    if not hasattr(controller, "singular_damping"):
        return 0.0
    return singular_damping(controller.singular_damping, n)


def _remedy(q0_given: bool) -> str:
    posture = ("choose another robot.q0 away from it (e.g. bend the elbow) or leave robot.q0 "
               "out for the default start posture, which is chosen for conditioning"
               if q0_given else "set robot.q0 away from it (e.g. bend the elbow)")
    return f"{posture}, or pick another robot.ee_frame"


def start_conditioning(robot: Any, controller: Any, q0: np.ndarray, q0_given: bool) -> Finding:
    """σ_min of the position Jacobian at every run's start posture q0 (B, n) [rad].

    Args:
        robot: The robot (its end-effector and task frames).
        controller: The controller or its config section (its ``singular_damping``, if any).
        q0: Start postures (B, n) [rad].
        q0_given: Whether ``robot.q0`` set them (it decides the remedy named).
    """
    from phantom_ctrl.sim.sanity import SINGULAR_SIGMA_M

    sigma = weakest_singular_value(robot, q0, task_rank(robot))
    b = int(np.argmin(sigma))
    s = float(sigma[b])
    scale = max(controller_damping(controller, robot.nv), SINGULAR_SIGMA_M)
    refuse = REFUSE_SHARE * scale
    where = f" (run {b})" if len(sigma) > 1 else ""
    frame = f"end-effector frame {robot.ee_frame!r}"
    if s < refuse:
        return Finding("start posture", "error", s / refuse, (
            f"robot.q0: the start posture{where} is singular for the {frame}: the smallest "
            f"singular value of its position Jacobian is σ_min = {s:.3g} m, below {refuse:.3g} m "
            f"(a third of the controller's damping λ = {scale:g} m: the damped inverse passes "
            f"under 10 % of a motion along that direction); {_remedy(q0_given)}"))
    if s < scale:
        return Finding("start posture", "warning", s / refuse, (
            f"the start pose is near-singular: smallest singular value of J is {s:.4f} m "
            f"(< {scale:g} m); {_remedy(q0_given)}"))
    return Finding("start posture", "ok", s / refuse, (
        f"σ_min of the position Jacobian at the start posture{where} is {s:.3g} m (refused "
        f"below {refuse:.3g} m)"))
