"""Constant set-point references in task space and in joint space."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from phantom_ctrl.components import TRAJECTORIES, Strict, Vec3
from phantom_ctrl.errors import ShapeError
from phantom_ctrl.model.terms import readonly
from phantom_ctrl.trajectories._validate import as_runs, as_times
from phantom_ctrl.trajectories.base import Reference

__all__ = ["SetPointCfg", "SetPoint", "JointSetPoint"]


def _constant(space: str, target: np.ndarray, t: np.ndarray) -> Reference:
    """Reference holding ``target`` (B, d) at every time of ``t`` (K,), at rest."""
    k = as_times(t).shape[0]
    pos = np.repeat(target[None], k, axis=0)
    return Reference(space=space, pos=pos, vel=np.zeros_like(pos), acc=np.zeros_like(pos))


class SetPoint:
    """A constant task-space target, at rest (zero velocity and acceleration).

    Args:
        x: Target end-effector position in the task frame, shape (3,) or (B, 3) [m].
        n_runs: Number of runs B when ``x`` is a single point (default 1).

    Raises:
        ShapeError: On a wrong shape, non-finite entries or a B that contradicts ``n_runs``.
    """

    def __init__(self, x: np.ndarray | list[float], n_runs: int = 1):
        self._x = readonly(as_runs(x, 3, n_runs, "x"))

    @property
    def target(self) -> np.ndarray:
        """Target position, shape (B, 3) [m] (read-only)."""
        return self._x

    def sample(self, t: np.ndarray) -> Reference:
        """Sample the set point at the times ``t`` (K,) [s]; arrays have shape (K, B, 3)."""
        return _constant("task", self._x, t)


class JointSetPoint:
    """A constant joint-space target, at rest (zero velocity and acceleration).

    Args:
        q: Target actuated joint positions, shape (n,) or (B, n) [rad].
        n_runs: Number of runs B when ``q`` is a single configuration (default 1).

    Raises:
        ShapeError: On a wrong shape, non-finite entries or a B that contradicts ``n_runs``.
    """

    def __init__(self, q: np.ndarray | list[float], n_runs: int = 1):
        q_arr = np.asarray(q, dtype=float)
        if q_arr.ndim not in (1, 2) or q_arr.shape[-1] == 0:
            raise ShapeError(f"q must have shape (n,) or (B, n), got {q_arr.shape}")
        self._q = readonly(as_runs(q_arr, q_arr.shape[-1], n_runs, "q"))

    @property
    def target(self) -> np.ndarray:
        """Target joint positions, shape (B, n) [rad] (read-only)."""
        return self._q

    @property
    def start(self) -> np.ndarray:
        """Joint configuration at t = 0 (the target itself), shape (B, n) [rad] (read-only)."""
        return self._q

    def sample(self, t: np.ndarray) -> Reference:
        """Sample the set point at the times ``t`` (K,) [s]; arrays have shape (K, B, n)."""
        return _constant("joint", self._q, t)


class SetPointCfg(Strict):
    """Hold a task-space point [m] (default: the start pose plus ``offset``)."""

    type: Literal["setpoint"]
    x: Vec3 | None = None
    offset: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])


@TRAJECTORIES.register(SetPointCfg)
def _from_config(tc: SetPointCfg, robot, q_start: np.ndarray, duration: float):
    """Hold ``x`` (or the start pose + ``offset``), starting at rest at the start pose."""
    x0 = robot.fk(q_start)
    target = np.asarray(tc.x if tc.x is not None else x0 + np.asarray(tc.offset), dtype=float)
    return SetPoint(target), q_start[None, :], np.zeros((1, robot.nv))
