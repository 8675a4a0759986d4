"""A least-squares sanity check of a recorded joint log against the URDF model.

How much of the measured torque the URDF model leaves unexplained, and how much an ordinary
least-squares identification on the first part of the log leaves on the rest:

1. the repeated samples (every signal equal to the previous row's) are dropped and the log is
   resampled linearly onto a uniform grid at its median interval (bridging dropped samples);
2. the velocity and the torque go through the same zero-phase Butterworth low-pass
   (``scipy.signal.filtfilt``), the acceleration is the central difference of the filtered
   velocity;
3. URDF residual: τ_f − RNEA_URDF(q, q̇_f, q̈_f) per joint;
4. least squares: Pinocchio's joint-torque regressor (10 inertial parameters per body) plus,
   per joint, viscous q̇, Coulomb tanh(q̇/ε) and offset columns, fitted (``lstsq``, columns
   scaled to unit norm) on the first ``fraction`` of the samples and evaluated on the rest
   (every ``stride``-th filtered sample).

RMS values are per joint and over all joints [N·m].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from pydantic import Field

from phantom_ctrl.components import Strict
from phantom_ctrl.errors import ConfigError, LogError, ModelError
from phantom_ctrl.model.robot import RobotModel

__all__ = ["CheckCfg", "LSCheck", "uniform_log", "filtered_motion", "ls_check"]


class CheckCfg(Strict):
    """Settings of the least-squares check.

    Attributes:
        fraction: Share of the samples (the first ones) the fit uses [-].
        cutoff: Cutoff of the Butterworth low-pass [Hz].
        order: Order of the Butterworth filter (applied forward and backward).
        coulomb_velocity: ε of the Coulomb column tanh(q̇/ε) [rad/s].
        stride: The regressor is formed every ``stride`` filtered samples (the low-pass
            leaves nothing the decimated rows miss; it bounds the regressor's memory).
    """

    fraction: float = Field(0.8, gt=0, lt=1)
    cutoff: float = Field(20.0, gt=0)
    order: int = Field(4, ge=1, le=8)
    coulomb_velocity: float = Field(0.02, gt=0)
    stride: int = Field(4, ge=1, le=100)


@dataclass(frozen=True)
class LSCheck:
    """The check's result; RMS values [N·m].

    Attributes:
        urdf_rms: URDF-model residual per joint over the whole log.
        urdf_rms_all: The same over all joints.
        urdf_rms_test: URDF-model residual per joint on the evaluation part.
        ls_rms_test: Least-squares residual per joint on the evaluation part.
        ls_rms_test_all: The same over all joints.
        ls_rms_fit: Least-squares residual per joint on the fitted part.
        n_fit: Samples fitted.
        n_test: Samples evaluated.
        dropped_repeats: Repeated samples dropped before resampling.
        fraction: Share of the log fitted [-].
        stride: Every how many filtered samples the regressor was formed.
    """

    urdf_rms: np.ndarray
    urdf_rms_all: float
    urdf_rms_test: np.ndarray
    ls_rms_test: np.ndarray
    ls_rms_test_all: float
    ls_rms_fit: np.ndarray
    n_fit: int
    n_test: int
    dropped_repeats: int
    fraction: float
    stride: int

    def as_dict(self) -> dict:
        """JSON-ready values, units in the keys."""
        return {"urdf_rms_Nm": self.urdf_rms.tolist(), "urdf_rms_all_Nm": self.urdf_rms_all,
                "urdf_rms_test_Nm": self.urdf_rms_test.tolist(),
                "ls_rms_test_Nm": self.ls_rms_test.tolist(),
                "ls_rms_test_all_Nm": self.ls_rms_test_all,
                "ls_rms_fit_Nm": self.ls_rms_fit.tolist(), "n_fit": self.n_fit,
                "n_test": self.n_test, "dropped_repeats": self.dropped_repeats,
                "fraction": self.fraction, "stride": self.stride}


def _rms(a: np.ndarray, axis: int | None = 0) -> np.ndarray:
    return np.sqrt(np.mean(a * a, axis=axis))


def uniform_log(
    t: np.ndarray, q: np.ndarray, v: np.ndarray, tau: np.ndarray
) -> tuple[float, np.ndarray, np.ndarray, np.ndarray, int]:
    """Repeats dropped, resampled onto a uniform grid: (dt [s], q, v, τ, repeats dropped).

    Raises:
        LogError: If the stamps do not increase or fewer than 10 samples remain.
    """
    if np.any(np.diff(t) <= 0):
        raise LogError("log: the stamps must increase strictly")
    signals = np.concatenate([q, v, tau], axis=1)
    repeat = np.zeros(t.size, dtype=bool)
    repeat[1:] = np.all(signals[1:] == signals[:-1], axis=1)
    t, signals = t[~repeat], signals[~repeat]
    if t.size < 10:
        raise LogError(f"log: {t.size} samples are too few for the check")
    dt = float(np.median(np.diff(t)))
    grid = t[0] + dt * np.arange(int(np.floor((t[-1] - t[0]) / dt)) + 1)
    out = np.column_stack([np.interp(grid, t, signals[:, i]) for i in range(signals.shape[1])])
    n = q.shape[1]
    return dt, out[:, :n], out[:, n:2 * n], out[:, 2 * n:], int(repeat.sum())


def filtered_motion(
    v: np.ndarray, tau: np.ndarray, dt: float, cfg: CheckCfg
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q̇_f, q̈_f, τ_f): the zero-phase low-passed velocity, its derivative, the torque.

    Raises:
        ConfigError: If the cutoff is not below the Nyquist frequency.
    """
    from scipy.signal import butter, filtfilt

    nyquist = 0.5 / dt
    if cfg.cutoff >= nyquist:
        raise ConfigError(f"params.check.cutoff: {cfg.cutoff:g} Hz is not below the Nyquist "
                          f"frequency {nyquist:g} Hz of the log")
    b, a = butter(cfg.order, cfg.cutoff / nyquist)
    v_f = filtfilt(b, a, v, axis=0)
    return v_f, np.gradient(v_f, dt, axis=0), filtfilt(b, a, tau, axis=0)


def _regressor(model: pin.Model, q: np.ndarray, v: np.ndarray, a: np.ndarray,
               eps: float) -> np.ndarray:
    """Rows (K·n, 10·n_bodies + 3n): inertial regressor, then viscous, Coulomb, offset."""
    data = model.createData()
    K, n = q.shape
    inertial = np.empty((K, n, 10 * (model.njoints - 1)))
    for k in range(K):
        inertial[k] = pin.computeJointTorqueRegressor(model, data, q[k], v[k], a[k])
    eye = np.eye(n)
    friction = np.concatenate([v[:, :, None] * eye, np.tanh(v / eps)[:, :, None] * eye,
                               np.broadcast_to(eye, (K, n, n))], axis=2)
    return np.concatenate([inertial, friction], axis=2).reshape(K * n, -1)


def _urdf_torque(model: pin.Model, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
    data = model.createData()
    return np.array([pin.rnea(model, data, q[k], v[k], a[k]) for k in range(q.shape[0])])


def ls_check(
    robot: RobotModel, t: np.ndarray, q: np.ndarray, v: np.ndarray, tau: np.ndarray,
    cfg: CheckCfg,
) -> LSCheck:
    """Run the check (module docstring) on a log of stamps t [s], q [rad], q̇ [rad/s], τ [N·m].

    Raises:
        ModelError: If the robot's coordinates are not Pinocchio's (coupled or non-revolute).
        LogError: On a log the check cannot use.
    """
    model = robot.pin_model
    if model.nq != model.nv or not np.array_equal(robot.G, np.eye(robot.nv)):
        raise ModelError(f"{robot.name}: the least-squares check needs uncoupled 1-dof joints")
    dt, q_u, v_u, tau_u, repeats = uniform_log(t, q, v, tau)
    v_f, a_f, tau_f = filtered_motion(v_u, tau_u, dt, cfg)
    residual = tau_f - _urdf_torque(model, q_u, v_f, a_f)
    K, n = q_u.shape
    split = int(round(cfg.fraction * K))
    if split < 10 or K - split < 10:
        raise LogError(f"log: {K} samples cannot be split {cfg.fraction:g} / "
                       f"{1 - cfg.fraction:g} for the check")
    rows = np.arange(0, K, cfg.stride)
    n_fit = int(np.searchsorted(rows, split))
    K, split = rows.size, n_fit
    q_u, v_f, a_f, tau_f = q_u[rows], v_f[rows], a_f[rows], tau_f[rows]
    Y = _regressor(model, q_u, v_f, a_f, cfg.coulomb_velocity)
    scale = np.linalg.norm(Y[:split * n], axis=0)
    scale[scale == 0] = 1.0
    theta, *_ = np.linalg.lstsq(Y[:split * n] / scale, tau_f[:split].reshape(-1), rcond=None)
    ls = tau_f - ((Y / scale) @ theta).reshape(K, n)
    test = residual[rows[split:]]
    return LSCheck(urdf_rms=_rms(residual), urdf_rms_all=float(_rms(residual, None)),
                   urdf_rms_test=_rms(test), ls_rms_test=_rms(ls[split:]),
                   ls_rms_test_all=float(_rms(ls[split:], None)), ls_rms_fit=_rms(ls[:split]),
                   n_fit=split, n_test=K - split, dropped_repeats=repeats,
                   fraction=cfg.fraction, stride=cfg.stride)
