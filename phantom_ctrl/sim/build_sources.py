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
    """Stribeck friction of the true plant (asymmetric if the section says), or None.

    A value the section leaves out is the robot's default
    (:func:`~phantom_ctrl.model.friction_defaults.default_friction`: Table I on the PHANToM,
    scaled to the effort limits on any other robot).
    """
    from phantom_ctrl.model.friction import StribeckFriction
    from phantom_ctrl.model.friction_defaults import (
        DEFAULT_SMOOTH_VELOCITY,
        default_friction,
        is_table_i,
    )

    if not cfg.enabled:
        return None
    base = default_friction(robot)
    values = {}
    for key in ("Fc", "Fs", "Fv", "vs"):
        given = getattr(cfg, key)
        val = np.asarray(base[key] if given is None else given, dtype=float)
        if val.shape != (robot.nv,):
            raise ConfigError(f"friction.{key}: expected {robot.nv} values, got {val.size}")
        values[key] = val
    optional = {}
    for key in ("Fc_negative", "Fs_negative", "offset"):  # the asymmetry: none by default
        given = getattr(cfg, key)
        if given is not None and len(given) != robot.nv:
            raise ConfigError(f"friction.{key}: expected {robot.nv} values, got {len(given)}")
        optional[key] = given
    smooth = cfg.smooth_velocity
    defaulted = any(getattr(cfg, k) is None for k in ("Fc", "Fs", "Fv", "vs"))
    if defaulted and "smooth_velocity" not in cfg.model_fields_set and not is_table_i(robot):
        smooth = DEFAULT_SMOOTH_VELOCITY
    return StribeckFriction(values["Fc"], values["Fs"], values["Fv"], values["vs"],
                            smooth_velocity=smooth, **optional)
