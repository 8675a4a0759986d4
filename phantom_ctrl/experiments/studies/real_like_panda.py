"""A realistic proxy of a real Franka Panda joint log, to develop the learner against.

A simulated Panda whose true plant differs from its URDF as a real one does (every body's
mass, centre of mass and rotational inertia perturbed by 20–30 %, physically consistent; an
unmodelled load on the flange: :mod:`phantom_ctrl.model.true_plant`), with asymmetric
friction and offsets (the ``friction:`` section), encoders and a filtered-difference velocity
(the ``sensors:`` section), follows one wide-range exciting joint trajectory under a
joint-space PD plus inverse dynamics on the URDF model
(:mod:`phantom_ctrl.controllers.joint_tracking`). The 1 kHz run is written as a real logger
would (stamp jitter, dropped samples, the first sample repeated:
:mod:`phantom_ctrl.experiments.studies.logger_stamps`) into the CSV the learner reads, with the
measured joint torque in ``tau_cmd`` and the ground truth beside it
(:mod:`phantom_ctrl.experiments.studies.real_like_log`), then checked by a least-squares fit
(:mod:`phantom_ctrl.experiments.studies.ls_check`).

The base config gives the robot, ``sim`` (dt, seed), ``friction``, ``sensors`` and the
``trajectory``; the log's length is ``params.duration`` (a row every period).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pinocchio as pin
from pydantic import Field

from phantom_ctrl.components import Gain, Strict
from phantom_ctrl.controllers.joint_tracking import JointTrackingCfg, JointTrackingController
from phantom_ctrl.errors import ConfigError
from phantom_ctrl.experiments.studies.logger_stamps import StampsCfg, logger_stamps
from phantom_ctrl.experiments.studies.ls_check import CheckCfg, LSCheck, ls_check
from phantom_ctrl.experiments.studies.real_like_log import (
    RecordedLog,
    Truth,
    recorded_log,
    write_csv,
    write_truth,
)
from phantom_ctrl.experiments.studies.real_like_report import motion_table, plant_table, report
from phantom_ctrl.model.estimate import EstimateModel
from phantom_ctrl.model.friction import StribeckFriction
from phantom_ctrl.model.robot import RobotModel
from phantom_ctrl.model.true_plant import BodyChange, TruePlantCfg, body_changes, true_plant
from phantom_ctrl.sim.build import build
from phantom_ctrl.sim.config import SimConfig, parse_config

__all__ = ["Params", "Motion", "RealLikeResult", "run", "write", "summary"]

#: The base sections this experiment uses (it brings its own controller and estimate).
BASE_KEYS = ("robot", "sim", "friction", "sensors", "trajectory")


class Params(Strict):
    """Parameters of the proxy log.

    Attributes:
        duration: Length of the log [s].
        name: File stem of the CSV (``<name>.csv``, ``<name>_truth.parquet``).
        plant: How the true plant differs from the URDF.
        controller: Gains of the joint-space tracking controller.
        torque_noise: Standard deviation of the torque sensor's white noise [N·m], one value
            or one per joint.
        noise_seed: Seed of the torque sensor's noise.
        stamps: The logger's jitter, stalls and repeated first sample.
        check: The least-squares sanity check.
    """

    duration: float = Field(21.0, ge=1.0)
    name: str = Field("real_like_panda", pattern=r"^[A-Za-z0-9_.-]+$")
    plant: TruePlantCfg = Field(default_factory=TruePlantCfg)
    controller: JointTrackingCfg = Field(default_factory=JointTrackingCfg)
    torque_noise: Gain = Field(default_factory=lambda: [0.08] * 4 + [0.05] * 3)
    noise_seed: int = Field(0, ge=0)
    stamps: StampsCfg = Field(default_factory=StampsCfg)
    check: CheckCfg = Field(default_factory=CheckCfg)


@dataclass(frozen=True)
class Motion:
    """What the robot did, per joint.

    Attributes:
        range: Peak-to-peak angle [rad].
        peak_velocity: Largest |q̇| [rad/s].
        peak_acceleration: Largest |q̈| [rad/s²].
        tracking_rms: RMS of q_d − q [rad].
        lowest_frame: Lowest height of a link frame's origin above the base [m] (all joints).
    """

    range: np.ndarray
    peak_velocity: np.ndarray
    peak_acceleration: np.ndarray
    tracking_rms: np.ndarray
    lowest_frame: float


@dataclass(frozen=True)
class RealLikeResult:
    """The proxy log, its truth and what was measured on it.

    Attributes:
        name: File stem of the outputs.
        recorded: The rows the learner reads.
        truth: Their ground truth.
        urdf: The URDF model (the controller's).
        plant: The true plant (perturbed bodies and the load).
        bodies: Per body, how the plant's differs from the URDF's (the load aside).
        load_mass: Mass of the unmodelled load [kg] (0 without).
        friction: The plant's friction law, or None.
        motion: What the robot did.
        check: The least-squares check.
        seconds: Wall time of the generation [s].
    """

    name: str
    recorded: RecordedLog
    truth: Truth
    urdf: RobotModel
    plant: RobotModel
    bodies: list[BodyChange]
    load_mass: float
    friction: StribeckFriction | None
    motion: Motion
    check: LSCheck
    seconds: float


def _check_base(base: SimConfig) -> None:
    """Refuse base sections the experiment would silently ignore or cannot log truthfully."""
    from phantom_ctrl.sim.config import SimConfig
    from phantom_ctrl.sim.robot_defaults import apply_robot_defaults

    # the robot's own defaults (estimate, controller) fill sections a config leaves out
    filled = SimConfig.model_validate(apply_robot_defaults(
        {"robot": base.robot.model_dump(exclude_unset=True)}))
    given = {k for k in base.model_fields_set
             if k not in filled.model_fields_set or getattr(base, k) != getattr(filled, k)}
    extra = sorted(given - set(BASE_KEYS))
    if extra:
        raise ConfigError(f"base.{extra[0]}: not used by the real_like_panda experiment (its own "
                          f"joint-space controller on the URDF model, free motion); base takes "
                          f"{', '.join(BASE_KEYS)}")
    fixed = sorted({"duration", "log_every"} & base.sim.model_fields_set)
    if fixed:
        raise ConfigError(f"base.sim.{fixed[0]}: the log has a row every period; set its "
                          f"length with params.duration [s]")
    sensors = base.sensors
    if sensors is not None and np.any(np.asarray(sensors.torque_noise) > 0):
        raise ConfigError("base.sensors.torque_noise: actuation noise is not supported here; the "
                          "measured torque's noise is params.torque_noise [N·m]")


def _sim_config(params: Params, base: SimConfig) -> SimConfig:
    raw = base.model_dump(mode="json", exclude_unset=True)
    raw["sim"] = {**raw.get("sim", {}), "duration": params.duration, "log_every": 1,
                  "engine": "numpy"}
    raw.update(observers=[], compensation={"source": "none"})
    return parse_config(raw)


def _noise(params: Params, K: int, n: int) -> np.ndarray:
    sigma = np.asarray(params.torque_noise, dtype=float)
    if sigma.ndim and sigma.shape != (n,):
        raise ConfigError(f"params.torque_noise: expected one value or {n}, got {sigma.size}")
    if np.any(sigma < 0):
        raise ConfigError(f"params.torque_noise must be >= 0 [N·m], got {sigma.tolist()}")
    return sigma * np.random.default_rng(params.noise_seed).standard_normal((K, n))


def _lowest_frame(robot: RobotModel, q: np.ndarray, every: int = 20) -> float:
    """Lowest height [m] above the base of the link frames past joint 2 (the shoulder's fixed)."""
    model = robot.pin_model
    data = model.createData()
    ids = [i for i, f in enumerate(model.frames) if f.parentJoint >= 3]
    low = np.inf
    for qk in q[::every]:
        pin.framesForwardKinematics(model, data, qk)
        low = min(low, min(data.oMf[i].translation[2] for i in ids))
    return float(low)


def _motion(truth: Truth, q_d: np.ndarray, urdf: RobotModel) -> Motion:
    return Motion(range=np.ptp(truth.q, axis=0), peak_velocity=np.abs(truth.v).max(axis=0),
                  peak_acceleration=np.abs(truth.qdd).max(axis=0),
                  tracking_rms=np.sqrt(np.mean((q_d - truth.q) ** 2, axis=0)),
                  lowest_frame=_lowest_frame(urdf, truth.q))


def run(params: Params, base: SimConfig, progress: bool = False) -> RealLikeResult:
    """Simulate the proxy log, record it as a logger would, check it (module docstring)."""
    start = time.perf_counter()
    _check_base(base)
    cfg = _sim_config(params, base)
    built = build(cfg)
    urdf = built.simulation.plant
    K, n = cfg.sim.n_periods, urdf.nv  # a row every period
    stamps = logger_stamps(K, cfg.sim.dt, params.stamps)  # everything checked before the run
    noise = _noise(params, K, n)
    if params.check.cutoff >= 0.5 / cfg.sim.dt:
        raise ConfigError(f"params.check.cutoff: {params.check.cutoff:g} Hz is not below the "
                          f"Nyquist frequency {0.5 / cfg.sim.dt:g} Hz of the log")
    plant, perturbed = true_plant(urdf, params.plant)
    traj = built.simulation.trajectory
    controller = JointTrackingController(traj, n, params.controller.stiffness,
                                         params.controller.damping)
    sim = replace(built.simulation, plant=plant, estimate=EstimateModel.from_robot(urdf),
                  controller=controller)
    log = sim.run(built.q0, built.v0, rng=np.random.default_rng(cfg.sim.seed),
                  progress=progress)
    delay = 0 if cfg.sensors is None else cfg.sensors.delay
    recorded, truth = recorded_log(log, plant, urdf, sim.friction, stamps, noise, delay)
    check = ls_check(urdf, recorded.t, recorded.q, recorded.v, recorded.tau_cmd, params.check)
    q_d = traj.sample(truth.t_sample).pos[:, 0]
    load = 0.0 if params.plant.load is None else params.plant.load.mass
    return RealLikeResult(params.name, recorded, truth, urdf, plant,
                          body_changes(urdf, perturbed), load,
                          sim.friction, _motion(truth, q_d, urdf), check,
                          time.perf_counter() - start)


def _fmt(values: np.ndarray, digits: int = 2) -> str:
    return " / ".join(f"{x:.{digits}f}" for x in values)


def summary(result: RealLikeResult) -> str:
    """The lines the command prints (every number with its unit)."""
    r, c = result.recorded, result.check
    gaps = np.diff(r.t)
    true_rms = np.sqrt(np.mean(result.truth.tau_int ** 2, axis=0))
    return "\n".join([
        f"{result.name}: {r.t[-1]:.2f} s, {r.t.size} rows; median interval "
        f"{1e3 * np.median(gaps):.3f} ms, {int(np.sum(gaps > 5e-3))} intervals > 5 ms "
        f"(longest {1e3 * gaps.max():.2f} ms), {int(result.truth.repeated.sum())} repeated "
        f"sample(s)",
        f"motion: range per joint {_fmt(result.motion.range)} rad, peak |v| "
        f"{_fmt(result.motion.peak_velocity)} rad/s",
        f"URDF-model residual RMS per joint (whole log, filtered q̈) {_fmt(c.urdf_rms)} N·m, "
        f"{c.urdf_rms_all:.2f} N·m over joints (true τ_int: {_fmt(true_rms)} N·m)",
        f"least squares (fitted on the first {100 * c.fraction:.0f} %, tested on the last "
        f"{100 * (1 - c.fraction):.0f} %; {c.n_fit} + {c.n_test} samples, every {c.stride}th): "
        f"residual RMS per joint {_fmt(c.ls_rms_test)} N·m, {c.ls_rms_test_all:.2f} N·m over "
        f"joints (URDF model there: {_fmt(c.urdf_rms_test)} N·m)",
        f"generated in {result.seconds:.1f} s",
    ])


def write(result: RealLikeResult, out: Path) -> str:
    """``<name>.csv``, ``<name>_truth.parquet``, metrics.json/.md and REPORT.md; the summary."""
    from phantom_ctrl.io.output import write_metrics

    write_csv(out / f"{result.name}.csv", result.recorded)
    write_truth(out / f"{result.name}_truth.parquet", result.truth)
    gaps = np.diff(result.recorded.t)
    metrics = {
        "rows": int(result.recorded.t.size), "duration_s": float(result.recorded.t[-1]),
        "median_interval_ms": 1e3 * float(np.median(gaps)),
        "intervals_above_5ms": int(np.sum(gaps > 5e-3)), "longest_interval_ms": 1e3 * gaps.max(),
        "repeated_rows": int(result.truth.repeated.sum()),
        "true_tau_int_rms_Nm": np.sqrt(np.mean(result.truth.tau_int ** 2, axis=0)).tolist(),
        "check": result.check.as_dict(),
        "motion": {"range_rad": result.motion.range.tolist(),
                   "peak_velocity_rad_s": result.motion.peak_velocity.tolist(),
                   "peak_acceleration_rad_s2": result.motion.peak_acceleration.tolist(),
                   "tracking_rms_rad": result.motion.tracking_rms.tolist(),
                   "lowest_frame_m": result.motion.lowest_frame},
        "bodies": [{"body": b.body, "mass_change_rel": b.mass,
                    "com_shift_per_radius_of_gyration": b.com, "inertia_change_rel": b.inertia}
                   for b in result.bodies],
        "load_kg": result.load_mass,
        "generation_s": result.seconds,
    }
    write_metrics(out, plant_table(result) + "\n\n" + motion_table(result), metrics)
    (out / "REPORT.md").write_text(report(result, summary(result)))
    return summary(result)
