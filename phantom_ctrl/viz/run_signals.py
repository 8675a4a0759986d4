"""World-frame signals of one run of a log, as the replay draws and frames them."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from phantom_ctrl.disturbances.virtual_fixture import FixtureRegion, VirtualFixture
from phantom_ctrl.errors import PhantomCtrlError, ShapeError
from phantom_ctrl.io.log import RunLog
from phantom_ctrl.model.coupling import CoordinateMap
from phantom_ctrl.model.robot import RobotModel
from phantom_ctrl.viz.camera import away_from_arm

__all__ = ["RunSignals", "Obstacles", "regions", "run_signals", "joint_positions"]

Obstacles = VirtualFixture | FixtureRegion | Sequence[VirtualFixture | FixtureRegion] | None


@dataclass(frozen=True)
class RunSignals:
    """World-frame signals of the kept rows of one run."""

    rows: np.ndarray
    theta: np.ndarray
    x: np.ndarray  # (K', 3) [m]
    x_des: np.ndarray | None  # (K', 3) [m]
    F: np.ndarray  # (K', 3) [N], zeros without F_contact
    away: np.ndarray  # direction off the arm at the start (camera side) [-]
    arm: np.ndarray  # (M, 3) [m]: joint positions over the run (framing)
    chain: np.ndarray  # (J, 3) [m]: the joints at the start, base first (camera direction)


def regions(obstacle: Obstacles) -> list[FixtureRegion]:
    """The obstacle regions (task frame) of None, one obstacle or a sequence of them."""
    if obstacle is None:
        return []
    items = [obstacle] if isinstance(obstacle, (VirtualFixture, FixtureRegion)) else obstacle
    out = []
    for item in items:
        if isinstance(item, VirtualFixture):
            item = item.region()
        if not isinstance(item, FixtureRegion):
            raise PhantomCtrlError(f"obstacle must be a VirtualFixture or FixtureRegion: {item!r}")
        out.append(item)
    return out


def _rows(log: RunLog, b: int, downsample: int) -> np.ndarray:
    if not isinstance(downsample, int) or downsample < 1:
        raise ShapeError(f"downsample must be an integer >= 1, got {downsample!r}")
    if not 0 <= b < log.n_runs:
        raise ShapeError(f"run b={b} out of range: the log has {log.n_runs} run(s)")
    if log.t.shape[0] < 1:
        raise ShapeError("the log has no samples")
    return np.arange(0, log.t.shape[0], downsample)


def joint_positions(robot: RobotModel, theta: np.ndarray, n_frames: int = 40) -> np.ndarray:
    """World positions of every joint at up to ``n_frames`` configurations, (M, 3) [m]."""
    model = robot.pin_model
    data = model.createData()
    cmap = CoordinateMap(model, robot.G)
    keep = np.unique(np.linspace(0, theta.shape[0] - 1, min(n_frames, theta.shape[0])).astype(int))
    out: list[np.ndarray] = []
    for q in cmap.config(theta[keep]):
        pin.forwardKinematics(model, data, q)
        out.extend(data.oMi[j].translation.copy() for j in range(1, model.njoints))
    return np.array(out).reshape(-1, 3)


def run_signals(log: RunLog, robot: RobotModel, b: int, downsample: int) -> RunSignals:
    """The world-frame signals of run ``b``, every ``downsample``-th row.

    Raises:
        ShapeError: On a bad ``b`` or ``downsample``, an empty log, or a log whose q does
            not fit the robot.
    """
    rows = _rows(log, b, downsample)
    theta = np.asarray(log["q"][rows, b], dtype=float)
    if theta.shape[1] != robot.nv:
        raise ShapeError(f"log q has {theta.shape[1]} coordinates, robot {robot.name} {robot.nv}")
    R, p = robot.task_pose
    x_task = np.asarray(log["x"][rows, b]) if "x" in log.signals else robot.fk(theta)
    x_des = np.asarray(log["x_des"][rows, b]) @ R.T + p if "x_des" in log.signals else None
    F = np.asarray(log["F_contact"][rows, b]) @ R.T if "F_contact" in log.signals else None
    model = robot.pin_model
    data = model.createData()
    pin.forwardKinematics(model, data, CoordinateMap(model, robot.G).config(theta[:1])[0])
    x = x_task @ R.T + p
    last = model.frames[model.getFrameId(robot.ee_frame)].parentJoint
    away = away_from_arm(x[0], data.oMi[min(1, model.njoints - 1)].translation,
                         data.oMi[last].translation)
    arm = joint_positions(robot, theta)
    n_joints = model.njoints - 1
    return RunSignals(rows, theta, x, x_des, np.zeros((rows.size, 3)) if F is None else F, away,
                      arm, arm[:n_joints])


