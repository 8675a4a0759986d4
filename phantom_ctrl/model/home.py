"""Default home posture per robot: where runs start and exciting trajectories are centred.

A simulation starts at ``robot.q0`` of its config; without one it starts at the robot's home
posture :func:`home_posture`:

* ``ur5``/``ur10``: q = [0, −1.57, 1.57, −1.57, −1.57, 0] rad (upper arm up, forearm
  horizontal, tool pointing down; position-Jacobian singular values 0.30–0.72 m for the UR5);
* ``panda``: q = [0, −0.785, 0, −2.356, 0, 1.571, 0.785] rad (franka's "ready" pose; position
  Jacobian singular values 0.28–0.57 m);
* every other robot (the PHANToM, a user's URDF): θ = 0, or the middle of the joint range for
  joints whose range excludes 0.

Both arm postures are well away from the elbow, shoulder and wrist singularities, so an
exciting trajectory of a few tenths of a radian around them stays non-singular.
"""

from __future__ import annotations

import numpy as np

from phantom_ctrl.model.robot import RobotModel

__all__ = ["HOME_POSTURES", "home_posture"]

_UR = (0.0, -1.57, 1.57, -1.57, -1.57, 0.0)
HOME_POSTURES: dict[str, tuple[float, ...]] = {
    "ur5": _UR,
    "ur10": _UR,
    "panda": (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785),
}


def home_posture(robot: RobotModel) -> np.ndarray:
    """The default home posture of a robot [rad], shape (n,) (see the module docstring).

    Args:
        robot: The robot; a posture in :data:`HOME_POSTURES` is used when its name is listed
            there and its joint count matches, otherwise zero clipped into the joint range.

    Returns:
        A fresh array within the robot's joint limits.
    """
    known = HOME_POSTURES.get(robot.name)
    if known is not None and len(known) == robot.nv:
        return np.array(known, dtype=float)
    zero = np.zeros(robot.nv)
    inside = (robot.q_lower <= zero) & (zero <= robot.q_upper)
    with np.errstate(invalid="ignore"):  # unbounded joints: inf − inf where zero is inside
        middle = 0.5 * (robot.q_lower + robot.q_upper)
    return np.where(inside, zero, middle)
