"""The default joint friction of a robot: Table I on the PHANToM, scaled to any other arm.

A ``friction:`` section (enabled, the default) takes each of ``Fc``, ``Fs``, ``Fv``, ``vs`` it
leaves out from :func:`default_friction`:

* the PHANToM (``phantom_premium``): Table I of the paper (Eq. (5), the sign function);
* any other robot, from each joint's effort limit τ_max [N·m] of its URDF (the larger a
  joint's drive, the larger its gearbox friction): Fc = 0.6 % τ_max, Fs = 1.2 Fc,
  Fv = Fc / (1 rad/s), vs = 0.02 rad/s, with the smooth sign tanh(q̇ / 0.05 rad/s) unless the
  section sets ``smooth_velocity``. On the UR5 (τ_max 150/28 N·m) and the Panda (87/12 N·m)
  these are within a factor 1.7 of the values in their shipped configs. A joint without a
  finite, positive effort limit takes the median of the robot's others (none: no friction).

An explicit per-joint list in the config always wins.
"""

from __future__ import annotations

import numpy as np

from phantom_ctrl.model.robot import RobotModel

__all__ = ["PHANTOM_NAME", "COULOMB_SHARE", "DEFAULT_SMOOTH_VELOCITY", "default_friction",
           "is_table_i"]

PHANTOM_NAME = "phantom_premium"
#: Coulomb level as a share of the joint's effort limit [-].
COULOMB_SHARE = 0.006
#: tanh(q̇ / ε) of the scaled default [rad/s] (a sign at 1 kHz chatters on a big arm).
DEFAULT_SMOOTH_VELOCITY = 0.05
_STATIC_RATIO, _VISCOUS_S, _STRIBECK_VELOCITY = 1.2, 1.0, 0.02


def is_table_i(robot: RobotModel) -> bool:
    """Whether the robot's default friction is Table I's (the PHANToM)."""
    return robot.name == PHANTOM_NAME and robot.nv == 3


def _efforts(robot: RobotModel) -> np.ndarray:
    tau = np.asarray(robot.effort_limit, dtype=float)
    good = np.isfinite(tau) & (tau > 0)
    fill = float(np.median(tau[good])) if good.any() else 0.0
    return np.where(good, tau, fill)


def default_friction(robot: RobotModel) -> dict[str, np.ndarray]:
    """Fc, Fs [N·m], Fv [N·m·s/rad] and vs [rad/s] per joint (module docstring)."""
    if is_table_i(robot):
        from phantom_ctrl.model.friction import StribeckFriction

        base = StribeckFriction.phantom()
        return {k: np.array(getattr(base, k)) for k in ("Fc", "Fs", "Fv", "vs")}
    Fc = COULOMB_SHARE * _efforts(robot)
    return {"Fc": Fc, "Fs": _STATIC_RATIO * Fc, "Fv": _VISCOUS_S * Fc,
            "vs": np.full(robot.nv, _STRIBECK_VELOCITY)}
