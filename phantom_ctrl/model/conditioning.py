"""How well a posture conditions the end-effector position task: σ of the 3 × n Jacobian.

The impedance and PD laws act on the end-effector *position*; J is its 3 × n Jacobian in the
task frame. Its smallest singular value σ_min [m per rad] is how far the end effector moves,
per radian, in the direction it moves least: near 0 the posture is singular there.

An arm whose every posture leaves a direction out (a planar arm never moves out of its plane)
has a *task rank* r < 3; its postures are judged by σ_r, the smallest of the r singular values
that some posture does give (:func:`task_rank`, :func:`weakest_singular_value`).
"""

from __future__ import annotations

import numpy as np

from phantom_ctrl.model.robot import RobotModel

__all__ = ["task_rank", "weakest_singular_value", "finite_range"]

#: Relative size below which a singular value counts as structurally zero.
_RANK_TOL = 1e-8


def finite_range(robot: RobotModel) -> tuple[np.ndarray, np.ndarray]:
    """The joint range with unbounded joints taken as [−π, π] about 0 [rad], (n,) each."""
    lo, hi = np.asarray(robot.q_lower, dtype=float), np.asarray(robot.q_upper, dtype=float)
    bounded = np.isfinite(lo) & np.isfinite(hi) & (lo < hi)
    return np.where(bounded, lo, -np.pi), np.where(bounded, hi, np.pi)


def _singular_values(robot: RobotModel, q: np.ndarray) -> np.ndarray:
    J = np.asarray(robot.jacobian(np.atleast_2d(np.asarray(q, dtype=float))))[..., :3, :]
    return np.linalg.svd(J, compute_uv=False)  # (B, min(3, n)), descending


def task_rank(robot: RobotModel, samples: int = 4) -> int:
    """The most independent directions the end effector moves in at any posture (≤ 3).

    Evaluated at a few postures spread over the joint ranges (a fixed seed, so it is the same
    every call).

    Args:
        robot: The robot.
        samples: Number of postures tried.
    """
    lo, hi = finite_range(robot)
    q = np.random.default_rng(0).uniform(lo, hi, size=(samples, robot.nv))
    sv = _singular_values(robot, q)
    return int(max(1, np.max(np.sum(sv > _RANK_TOL * np.maximum(sv[:, :1], 1.0), axis=1))))


def weakest_singular_value(robot: RobotModel, q: np.ndarray, rank: int | None = None) -> np.ndarray:
    """σ_r of the position Jacobian at the postures q (B, n) or (n,) [m/rad], shape (B,).

    Args:
        robot: The robot.
        q: Postures [rad].
        rank: The task rank r (:func:`task_rank`); None computes it.
    """
    r = task_rank(robot) if rank is None else rank
    return _singular_values(robot, q)[:, r - 1]
