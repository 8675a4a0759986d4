"""Building trajectories, disturbances and friction from their config sections.

Trajectories and disturbances are built by the factories their modules register
(:mod:`phantom_ctrl.components`); no list of types is kept here.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from phantom_ctrl.components import DISTURBANCES, TRAJECTORIES
from phantom_ctrl.disturbances.payload import up_axis
from phantom_ctrl.errors import ConfigError
from phantom_ctrl.model.robot import RobotModel
from phantom_ctrl.sim import config as C

__all__ = ["build_trajectory", "build_disturbances", "build_friction", "up_axis"]


def build_trajectory(
    cfg: C.SimConfig, robot: RobotModel, q_start: np.ndarray
) -> tuple[Any, np.ndarray, np.ndarray]:
    """The trajectory and the initial state (B, n) that starts every run on it."""
    return TRAJECTORIES.build(cfg.trajectory, robot, q_start, cfg.sim.duration)


def build_disturbances(cfg: C.SimConfig, robot: RobotModel, traj: Any) -> tuple[list, float]:
    """The disturbance sources and the rigid payload mass [kg] to attach to the plant."""
    out: list[Any] = []
    rigid = 0.0
    for i, dc in enumerate(cfg.disturbances):
        source, mass = DISTURBANCES.build(dc, robot, f"disturbances[{i}]")
        if source is not None:
            out.append(source)
        rigid += mass
    return out, rigid


def build_friction(cfg: C.FrictionCfg, robot: RobotModel) -> Any:
    """Stribeck friction of the true plant, or None when disabled."""
    from phantom_ctrl.model.friction import StribeckFriction

    if not cfg.enabled:
        return None
    base = StribeckFriction.phantom()
    values = {}
    for key in ("Fc", "Fs", "Fv", "vs"):
        given = getattr(cfg, key)
        if given is None and robot.nv != len(getattr(base, key)):
            raise ConfigError(
                f"friction.{key}: the Table I default has 3 values; give {robot.nv} for "
                f"{robot.name} (or set friction.enabled: false)"
            )
        val = np.asarray(getattr(base, key) if given is None else given, dtype=float)
        if val.shape != (robot.nv,):
            raise ConfigError(f"friction.{key}: expected {robot.nv} values, got {val.size}")
        values[key] = val
    return StribeckFriction(values["Fc"], values["Fs"], values["Fv"], values["vs"],
                            smooth_velocity=cfg.smooth_velocity)
