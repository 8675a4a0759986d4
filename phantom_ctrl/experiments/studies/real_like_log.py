"""A simulated run as a real robot's recorded log, with its ground truth beside it.

The recorded log is what the robot's logger writes
(:mod:`phantom_ctrl.experiments.studies.logger_stamps` decides the rows and stamps): the
measured angles and velocities (the ``sensors:`` section's encoders and filtered differences;
the true state without it) and the **measured joint torque**, the torque acting on the joints
(the command the motors apply, after the actuation delay) plus seeded white torque-sensor noise.
Its CSV has the learner's columns ``t, q_i, v_i, tau_cmd_i`` (1-based), ``tau_cmd`` holding that
measured torque.

The ground truth per row: the true state and acceleration of the plant, the applied torque,
the sensor noise, the plant's friction and the internal disturbance relative to the URDF
model, τ_int = M̂ q̈ + Ŝ q̇ + ĝ − τ = −[τ_fric + ΔM q̈ + ΔS q̇ + Δg] (hats: the URDF
model; Δ: plant − URDF, the load included), and the external torque (zero in free motion).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from phantom_ctrl.experiments.studies.logger_stamps import Stamps
from phantom_ctrl.io.log import RunLog
from phantom_ctrl.model.robot import RobotModel

__all__ = ["RecordedLog", "Truth", "applied_torque", "recorded_log", "write_csv", "write_truth",
           "read_csv", "CSV_FORMATS"]

#: printf formats of the CSV's columns: stamps to 0.1 µs, angles to 0.1 µrad, velocities
#: to 0.1 µrad/s, torques to 1 µN·m (far below the quantum, the filter's noise, the sensor's).
CSV_FORMATS = {"t": "%.7f", "q": "%.7f", "v": "%.7f", "tau_cmd": "%.6f"}


@dataclass(frozen=True)
class RecordedLog:
    """The rows a learner reads.

    Attributes:
        t: Stamps (R,) [s].
        q: Measured joint angles (R, n) [rad].
        v: Measured joint velocities (R, n) [rad/s].
        tau_cmd: Measured joint torques (R, n) [N·m].
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tau_cmd: np.ndarray


@dataclass(frozen=True)
class Truth:
    """Ground truth of every row of a :class:`RecordedLog` ((R,) or (R, n) arrays).

    Attributes:
        t: The row's stamp [s] (the CSV's ``t``).
        index: The control period whose sample the row carries.
        repeated: Whether the row repeats the previous row's sample.
        t_sample: The sample's true time k·dt [s].
        q: True joint angles [rad].
        v: True joint velocities [rad/s].
        qdd: True joint accelerations [rad/s²].
        tau_applied: Torque acting on the joints [N·m] (the measured torque without noise).
        tau_noise: The torque sensor's noise [N·m].
        tau_fric: The plant's friction torque [N·m].
        tau_int: Internal disturbance relative to the URDF model [N·m] (module docstring).
        tau_ext: External torque [N·m].
    """

    t: np.ndarray
    index: np.ndarray
    repeated: np.ndarray
    t_sample: np.ndarray
    q: np.ndarray
    v: np.ndarray
    qdd: np.ndarray
    tau_applied: np.ndarray
    tau_noise: np.ndarray
    tau_fric: np.ndarray
    tau_int: np.ndarray
    tau_ext: np.ndarray


def applied_torque(tau_cmd: np.ndarray, delay: int) -> np.ndarray:
    """The torque the motors apply (K, n) [N·m]: the command ``delay`` periods earlier."""
    out = np.zeros_like(tau_cmd)
    out[delay:] = tau_cmd[:tau_cmd.shape[0] - delay]
    return out


def _per_sample(robot: RobotModel, fn: Any, *arrays: np.ndarray) -> np.ndarray:
    model = robot.pin_model
    data = model.createData()
    return np.array([fn(model, data, *row) for row in zip(*arrays, strict=True)])


def recorded_log(
    log: RunLog, plant: RobotModel, urdf: RobotModel, friction: Any, stamps: Stamps,
    noise: np.ndarray, delay: int,
) -> tuple[RecordedLog, Truth]:
    """The recorded log and its truth from a run's 1 kHz log (one run, free motion).

    Args:
        log: The simulation's log, a row every period.
        plant: The true plant (uncoupled 1-dof joints: Pinocchio's coordinates).
        urdf: The URDF model.
        friction: The plant's friction (``torque(v)``), or None.
        stamps: The logger's rows.
        noise: Torque-sensor noise of every sample (K, n) [N·m].
        delay: Actuation delay [periods].
    """
    q, v, ext = (np.ascontiguousarray(log[name][:, 0]) for name in ("q", "v", "tau_ext"))
    applied = applied_torque(log["tau_cmd"][:, 0], delay)
    fric = np.zeros_like(q) if friction is None else friction.torque(v)
    qdd = _per_sample(plant, pin.aba, q, v, applied + ext - fric)
    tau_int = _per_sample(urdf, pin.rnea, q, v, qdd) - applied - ext
    k = stamps.index
    recorded = RecordedLog(t=stamps.t, q=log.measured("q")[k, 0], v=log.measured("v")[k, 0],
                           tau_cmd=(applied + noise)[k])
    truth = Truth(t=stamps.t, index=k, repeated=stamps.repeated,
                  t_sample=np.asarray(log.t)[k], q=q[k], v=v[k], qdd=qdd[k],
                  tau_applied=applied[k], tau_noise=noise[k], tau_fric=fric[k],
                  tau_int=tau_int[k], tau_ext=ext[k])
    return recorded, truth


def _columns(record: Any) -> dict[str, np.ndarray]:
    """Flat columns of a record: 1-D fields as they are, (R, n) ones as ``name_i``."""
    out: dict[str, np.ndarray] = {}
    for f in fields(record):
        a = np.asarray(getattr(record, f.name))
        if a.ndim == 1:
            out[f.name] = a
        else:
            out.update({f"{f.name}_{i + 1}": a[:, i] for i in range(a.shape[1])})
    return out


def write_csv(path: Path, recorded: RecordedLog) -> Path:
    """Write the learner's CSV: ``t, q_i, v_i, tau_cmd_i`` with :data:`CSV_FORMATS`."""
    cols = _columns(recorded)
    formats = [CSV_FORMATS[name.rsplit("_", 1)[0] if name != "t" else "t"] for name in cols]
    table = np.column_stack(list(cols.values()))
    np.savetxt(path, table, fmt=formats, delimiter=",", header=",".join(cols), comments="")
    return path


def write_truth(path: Path, truth: Truth) -> Path:
    """Write the ground truth as Parquet, one row per CSV row (units in :class:`Truth`)."""
    import pandas as pd

    cols = _columns(truth)
    cols["repeated"] = cols["repeated"].astype(np.int8)
    pd.DataFrame(cols).to_parquet(path, index=False)
    return path


def read_csv(path: Path, n: int) -> RecordedLog:
    """Read a CSV :func:`write_csv` wrote, for n joints."""
    table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return RecordedLog(t=table[:, 0], q=table[:, 1:1 + n], v=table[:, 1 + n:1 + 2 * n],
                       tau_cmd=table[:, 1 + 2 * n:1 + 3 * n])
