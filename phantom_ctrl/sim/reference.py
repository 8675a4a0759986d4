"""Sampling a trajectory over the horizon and mapping joint-space references to task space."""

from __future__ import annotations

import numpy as np

from phantom_ctrl.errors import ConfigError
from phantom_ctrl.model.robot import RobotModel
from phantom_ctrl.trajectories.base import Trajectory

__all__ = ["task_reference"]


def task_reference(
    robot: RobotModel, trajectory: Trajectory, t: np.ndarray, B: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Desired task motion (x_d, ẋ_d, ẍ_d), each (K, B, 3) [m, m/s, m/s²].

    Joint-space references (q_d, q̇_d, q̈_d) are mapped with the robot's kinematics:
    x_d = fk(q_d), ẋ_d = J q̇_d, ẍ_d = J q̈_d + J̇ q̇_d.
    """
    ref = trajectory.sample(t)
    pos, vel, acc = (np.asarray(a, dtype=float) for a in (ref.pos, ref.vel, ref.acc))
    if pos.ndim != 3 or pos.shape[:2] != (len(t), B) and pos.shape[1] != 1:
        raise ConfigError(
            f"trajectory gives references of shape {pos.shape}; expected ({len(t)}, {B}, d)"
        )
    if pos.shape[1] == 1 and B > 1:
        pos, vel, acc = (np.broadcast_to(a, (len(t), B, a.shape[2])) for a in (pos, vel, acc))
    if ref.space == "task":
        return pos, vel, acc
    if ref.space != "joint":
        raise ConfigError(f"unknown reference space {ref.space!r}")
    K, _, n = pos.shape
    flat = [a.reshape(K * B, n) for a in (pos, vel, acc)]
    x, xd, xdd = robot.task_motion(*flat)
    return tuple(a.reshape(K, B, 3) for a in (x, xd, xdd))  # type: ignore[return-value]
