"""Default home posture per robot: where runs start and exciting trajectories are centred.

A simulation starts at ``robot.q0`` of its config; without one it starts at the robot's home
posture :func:`home_posture`:

* ``phantom_premium`` (the PHANToM): θ = 0 (the paper's start, the device frame's origin);
* ``ur5``/``ur10`` (and the other UR arms of example-robot-data): q = [0, −1.57, 1.57, −1.57,
  −1.57, 0] rad (upper arm up, forearm horizontal, tool pointing down; position-Jacobian
  singular values 0.30–0.72 m for the UR5);
* ``panda``: q = [0, −0.785, 0, −2.356, 0, 1.571, 0.785] rad (franka's "ready" pose; position
  Jacobian singular values 0.28–0.57 m);
* every other robot (a user's URDF, any other example-robot-data arm): the posture among
  candidates around the middle of the ranges whose position Jacobian is best conditioned for
  the end-effector frame (:func:`conditioned_posture`). The search starts at θ = 0, or the
  middle of the joint range for joints whose range excludes 0 (moved to a tenth of the range
  from a limit it is closer to than that), and moves one joint at a time
  by ±1/8 and ±1/4 of its range (of 2π for an unbounded joint), keeping a tenth of the range
  from either limit, to the candidate with the largest smallest singular value σ_min(J)
  (:mod:`phantom_ctrl.model.conditioning`), two passes over the joints. It is deterministic:
  the same robot and frame give the same posture.

The listed arm postures are well away from the elbow, shoulder and wrist singularities, so an
exciting trajectory of a few tenths of a radian around them stays non-singular.
"""

from __future__ import annotations

import numpy as np

from phantom_ctrl.model.conditioning import finite_range, task_rank, weakest_singular_value
from phantom_ctrl.model.robot import RobotModel

__all__ = ["HOME_POSTURES", "home_posture", "middle_posture", "conditioned_posture"]

_UR = (0.0, -1.57, 1.57, -1.57, -1.57, 0.0)
HOME_POSTURES: dict[str, tuple[float, ...]] = {
    "phantom_premium": (0.0, 0.0, 0.0),
    "ur5": _UR,
    "ur10": _UR,
    **{name: _UR for name in ("ur3", "ur3_limited", "ur3_gripper", "ur5_limited",
                              "ur5_gripper", "ur10_limited")},
    "panda": (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785),
}
#: Steps of the search, as fractions of a joint's range.
_STEPS = (-0.25, 0.25, -0.125, 0.125)
#: Share of its range a candidate keeps from either limit of a joint.
_KEEP = 0.1
#: Relative gain in σ_min a candidate must bring to be taken.
_GAIN = 1e-3


def home_posture(robot: RobotModel) -> np.ndarray:
    """The default home posture of a robot [rad], shape (n,) (see the module docstring).

    Args:
        robot: The robot; a posture in :data:`HOME_POSTURES` is used when its name is listed
            there and its joint count matches, otherwise :func:`conditioned_posture`.

    Returns:
        A fresh array within the robot's joint limits.
    """
    known = HOME_POSTURES.get(robot.name)
    if known is not None and len(known) == robot.nv:
        return np.array(known, dtype=float)
    return conditioned_posture(robot)


def middle_posture(robot: RobotModel) -> np.ndarray:
    """θ = 0, or the middle of the range for joints whose range excludes 0 [rad], (n,)."""
    zero = np.zeros(robot.nv)
    inside = (robot.q_lower <= zero) & (zero <= robot.q_upper)
    with np.errstate(invalid="ignore"):  # unbounded joints: inf − inf where zero is inside
        middle = 0.5 * (robot.q_lower + robot.q_upper)
    return np.where(inside, zero, middle)


def conditioned_posture(robot: RobotModel, passes: int = 2) -> np.ndarray:
    """The best-conditioned candidate posture around the middle of the ranges [rad], (n,).

    Args:
        robot: The robot (its end-effector and task frames define J).
        passes: Passes of the one-joint-at-a-time search (module docstring).

    Returns:
        A fresh array inside the joint limits.
    """
    lo, hi = finite_range(robot)
    span = hi - lo
    bounded = np.isfinite(robot.q_lower) & np.isfinite(robot.q_upper)
    inner = np.where(bounded, _KEEP * span, 0.0)
    q = np.clip(middle_posture(robot), lo + inner, hi - inner)
    rank = task_rank(robot)
    best = float(weakest_singular_value(robot, q, rank)[0])
    for _ in range(passes):
        for i in range(robot.nv):
            trial = np.repeat(q[None], len(_STEPS), axis=0)
            trial[:, i] += np.asarray(_STEPS) * span[i]
            keep = np.ones(len(_STEPS), dtype=bool)
            if bounded[i]:
                margin = _KEEP * span[i]
                keep = (trial[:, i] >= lo[i] + margin) & (trial[:, i] <= hi[i] - margin)
            if not keep.any():
                continue
            sigma = weakest_singular_value(robot, trial[keep], rank)
            j = int(np.argmax(sigma))
            if sigma[j] > best * (1.0 + _GAIN):
                best, q = float(sigma[j]), trial[keep][j]
    return np.array(q, dtype=float)
