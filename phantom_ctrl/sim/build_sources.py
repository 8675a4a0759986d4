"""Building trajectories, disturbances and friction from their config sections."""

from __future__ import annotations

from typing import Any

import numpy as np

from phantom_ctrl.errors import ConfigError
from phantom_ctrl.model.robot import RobotModel
from phantom_ctrl.sim import config as C

__all__ = ["build_trajectory", "build_disturbances", "build_friction", "up_axis"]


def build_trajectory(
    cfg: C.SimConfig, robot: RobotModel, q_start: np.ndarray
) -> tuple[Any, np.ndarray, np.ndarray]:
    """The trajectory and the initial state (B, n) that starts every run on it."""
    from phantom_ctrl.trajectories import ExcitingTrajectory, FigureEight, SetPoint

    tc = cfg.trajectory
    if isinstance(tc, C.ExcitingCfg):
        lower, upper, center = _exciting_box(tc, robot, q_start)
        traj = ExcitingTrajectory.random(
            tc.n_runs, lower, upper, tc.v_max, tc.a_max,
            n_harmonics=tc.n_harmonics, base_frequency=tc.base_frequency,
            duration=cfg.sim.duration, margin=tc.margin, rng_or_seed=tc.seed, q_center=center,
        )
        q0 = np.array(traj.start)
        return traj, q0, np.zeros_like(q0)
    x0 = robot.fk(q_start)
    if isinstance(tc, C.FigureEightCfg):
        # Eq. (9) starts at center + (0, R, 0) moving; start the robot on it, at its velocity.
        center = x0 - np.array([0.0, tc.R, 0.0]) if tc.ramp_time == 0 else x0
        eight = FigureEight(center, R=tc.R, period=tc.period, ramp_time=tc.ramp_time)
        xdot0 = eight.sample(np.zeros(1)).vel[0, 0]
        v0 = np.linalg.lstsq(robot.jacobian(q_start), xdot0, rcond=None)[0]
        return eight, q_start[None, :], v0[None, :]
    target = np.asarray(tc.x if tc.x is not None else x0 + np.asarray(tc.offset), dtype=float)
    return SetPoint(target), q_start[None, :], np.zeros((1, robot.nv))


def _exciting_box(
    tc: C.ExcitingCfg, robot: RobotModel, q_start: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Joint box [rad] of an exciting trajectory: centre ± half_range within the limits."""
    center = q_start if tc.q_center is None else np.asarray(tc.q_center, dtype=float)
    if center.shape != (robot.nv,):
        raise ConfigError(f"trajectory.q_center: expected {robot.nv} values, got {center.size}")
    half = np.broadcast_to(np.asarray(tc.half_range, dtype=float), (robot.nv,))
    if np.any(half <= tc.margin):
        raise ConfigError("trajectory.half_range must exceed trajectory.margin [rad]")
    lower = np.maximum(robot.q_lower, center - half - tc.margin)
    upper = np.minimum(robot.q_upper, center + half + tc.margin)
    if np.any(center <= lower) or np.any(center >= upper):
        raise ConfigError("trajectory.q_center must lie inside the joint limits")
    return lower, upper, center


def build_disturbances(cfg: C.SimConfig, robot: RobotModel, traj: Any) -> tuple[list, float]:
    """The disturbance sources and the rigid payload mass [kg] to attach to the plant."""
    from phantom_ctrl import disturbances as D

    out: list[Any] = []
    rigid = 0.0
    for i, dc in enumerate(cfg.disturbances):
        where = f"disturbances[{i}]"
        if isinstance(dc, C.PayloadCfg):
            if dc.rigid:
                if dc.start_time > 0:
                    raise ConfigError(f"{where}: a rigid payload cannot have a start_time")
                rigid += dc.mass
            else:
                out.append(D.PayloadWeight(mass=dc.mass, start_time=dc.start_time,
                                           up_axis=up_axis(robot)))
        elif isinstance(dc, C.FourierForceCfg):
            out.append(D.FourierForce(scale=dc.scale, start_time=dc.start_time))
        elif isinstance(dc, C.VirtualFixtureCfg):
            out.append(_fixture(dc, where))
        elif isinstance(dc, C.HumanCfg):
            out.append(D.HumanForce.ramp_hold_release(
                dc.direction, dc.magnitude, dc.t_start, dc.t_ramp, dc.t_hold, dc.t_release))
        elif isinstance(dc, C.JointTorqueCfg):
            tau = np.asarray(dc.torque, dtype=float)
            if tau.shape != (robot.nv,):
                raise ConfigError(f"{where}.torque: expected {robot.nv} values, got {tau.size}")
            out.append(D.JointTorque(tau, external=dc.external))
    return out, rigid


def up_axis(robot: RobotModel) -> np.ndarray:
    """Task-frame unit vector against the model's gravity (y for the PHANToM, z for UR5/Panda).

    Components below 1e-12 (rounding of the task-frame rotation) are zeroed, so the PHANToM's
    device frame gives exactly (0, 1, 0).
    """
    g = np.asarray(robot.pin_model.gravity.linear, dtype=float)
    norm = float(np.linalg.norm(g))
    if norm == 0.0:
        raise ConfigError(f"robot {robot.name!r} has zero gravity: a payload weight is undefined")
    R, _ = robot.task_pose
    up = R.T @ (-g / norm)
    up[np.abs(up) < 1e-12] = 0.0
    return up / np.linalg.norm(up)


def _fixture(dc: C.VirtualFixtureCfg, where: str) -> Any:
    from phantom_ctrl.disturbances import Box, HalfSpace

    if dc.shape == "halfspace":
        if dc.point is None or dc.normal is None:
            raise ConfigError(f"{where}: a halfspace needs 'point' and 'normal'")
        return HalfSpace(dc.point, dc.normal, stiffness=dc.stiffness, damping=dc.damping)
    if dc.lower is None or dc.upper is None:
        raise ConfigError(f"{where}: a box needs 'lower' and 'upper'")
    return Box(dc.lower, dc.upper, stiffness=dc.stiffness, damping=dc.damping)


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
