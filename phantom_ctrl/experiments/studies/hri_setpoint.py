"""Beyond the paper: set-point regulation with a human push, and sensorless force estimation.

The paper's fNN is trained on exciting trajectories only, so it never sees the robot at rest
(§III-F, "Limitations"). Here the robot regulates its start pose (impedance, Eq. (3), or
Eq. (4) PD + ĝ, K_m = 7.5 N/m) while a simulated human pushes the end effector with a
ramp–hold–release force in several directions and magnitudes. Three conditions:

- ``ndob``: NDOB compensation; the observer cancels the human's force too (robot stays put).
- ``fnn_traj``: learned τ_int compensation, fNN trained on exciting trajectories (the paper's).
- ``fnn_both``: learned τ_int compensation, trained on exciting trajectories *and* set-point
  holds with slow quintic approaches (:class:`~phantom_ctrl.trajectories.HoldsTrajectory`),
  collected with the same protocol (impedance + NDOB compensation, free motion, internal
  sources only).

With a model that has learned τ_int at rest (gravity-model error, friction), only the internal
part is removed and the closed loop is the designed impedance: x − x_d → K_m⁻¹ F. Static
friction (Table I: Fs up to 3.5 mN·m, ≈ 16 mN at the 0.215 m lever arm) makes the robot stick
short of that by up to about Fs / (J K_m) ≈ 2 mm. Every run also logs the sensorless force
F̂_ext = (Jᵀ)⁺ (τ̂_NDOB − NN) (:mod:`phantom_ctrl.learning.force`) as ``F_ext_hat``; in the
``ndob`` condition the separation uses the ``fnn_both`` model (it is not in the loop there).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from phantom_ctrl.errors import ConfigError
from phantom_ctrl.experiments.paper import framework as fw
from phantom_ctrl.io.log import RunLog
from phantom_ctrl.learning.dataset import Dataset
from phantom_ctrl.learning.factory import make_regressor
from phantom_ctrl.learning.features import FeatureRegressor
from phantom_ctrl.learning.force import DEFAULT_DAMPING, DEFAULT_THRESHOLD, attach_force_estimate
from phantom_ctrl.sim.build import build
from phantom_ctrl.sim.config import SimConfig, parse_config

__all__ = [
    "QUICK", "Params", "HoldsParams", "Push", "PushMetrics", "HriResult", "collect_holds",
    "train_models", "run_conditions", "push_metrics", "run", "metrics_table", "plot", "write",
    "report_section",
]

Condition = Literal["ndob", "fnn_traj", "fnn_both"]
CONDITIONS: tuple[Condition, ...] = ("ndob", "fnn_traj", "fnn_both")
LABELS = {"ndob": "NDOB compensation", "fnn_traj": "fNN, trajectories only (paper)",
          "fnn_both": "fNN, trajectories + holds (ours)"}
MAX_DISPLACEMENT_M = 0.03
#: Extra quick-size params (on top of ``phantom_ctrl.reproduce.QUICK``) for notebooks/reports.
QUICK = {
    "holds": {"n_runs": 4, "duration": 12.0}, "t_hold": 3.0, "duration": 6.5,
    "pushes": [{"direction": [1.0, 0.0, 0.0], "magnitude": 0.2},
               {"direction": [0.0, -1.0, 0.0], "magnitude": 0.2},
               {"direction": [0.0, 0.0, 1.0], "magnitude": 0.1}],
}
_Feature = Literal["x", "xdot", "tanh_xdot"]


class _Frozen(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class HoldsParams(_Frozen):
    """Set-point training runs: random targets in start ± half_range ([m] or [rad])."""

    n_runs: int = Field(12, ge=1)
    duration: float = Field(20.0, gt=0)
    approach_time: float = Field(2.0, gt=0)
    hold_time: float = Field(2.0, gt=0)
    half_range: float | list[float] = 0.03
    space: Literal["task", "joint"] = "task"
    seed: int = Field(500, ge=0)


class Push(_Frozen):
    """One human push: task-frame direction (normalised) and magnitude [N]."""

    direction: list[float] = Field(min_length=3, max_length=3)
    magnitude: float = Field(gt=0)


def _default_pushes() -> list[Push]:
    axes = [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]]
    pushes = [Push(direction=[float(a) for a in d], magnitude=0.2) for d in axes]
    return pushes + [Push(direction=[1.0, 0.0, 0.0], magnitude=m) for m in (0.1, 0.05)]


class Params(fw.Params):
    """Framework training parameters plus the holds, the pushes and their timing [s]."""

    holds: HoldsParams = Field(default_factory=lambda: HoldsParams.model_validate({}))
    features: list[_Feature] = Field(default_factory=lambda: ["x", "xdot"])  # type: ignore[arg-type]
    velocity_scale: float = Field(0.005, gt=0)
    pushes: list[Push] = Field(default_factory=_default_pushes, min_length=1)
    t_start: float = Field(0.5, ge=0)
    t_ramp: float = Field(1.0, gt=0)
    t_hold: float = Field(5.0, gt=0)
    t_release: float = Field(1.0, gt=0)
    duration: float = Field(9.0, gt=0)
    steady_fraction: float = Field(0.4, gt=0, le=1)
    conditions: list[Condition] = Field(default_factory=lambda: list(CONDITIONS), min_length=1)
    force_damping: float = Field(DEFAULT_DAMPING, ge=0)
    force_threshold: float = Field(DEFAULT_THRESHOLD, ge=0)

    @model_validator(mode="after")
    def _timing(self) -> Params:
        if self.t_start + self.t_ramp + self.t_hold + self.t_release > self.duration:
            raise ValueError("duration must cover t_start + t_ramp + t_hold + t_release")
        return self


@dataclass(frozen=True)
class PushMetrics:
    """Steady response to one push.

    Attributes:
        direction: Unit push direction (3,).
        magnitude_N: Push magnitude [N].
        expected_mm: Designed displacement along the push, d·K_m⁻¹F [mm].
        displacement_ratio: Steady displacement along the push / expected [-] (1 = impedance).
        off_axis_mm: Steady displacement orthogonal to the push [mm].
        force_nrmse: ‖F̂_ext − F_ext‖ RMS / ‖F_ext‖ RMS over the hold plateau [-].
    """

    direction: np.ndarray
    magnitude_N: float
    expected_mm: float
    displacement_ratio: float
    off_axis_mm: float
    force_nrmse: float

    def as_dict(self) -> dict[str, Any]:
        """JSON-friendly form."""
        return {"direction": self.direction.tolist(), "magnitude_N": self.magnitude_N,
                "expected_mm": self.expected_mm, "displacement_ratio": self.displacement_ratio,
                "off_axis_mm": self.off_axis_mm, "force_nrmse": self.force_nrmse}


@dataclass(frozen=True)
class HriResult:
    """Logs (one batch per condition, one run per push), models and metrics."""

    params: Params
    logs: dict[str, RunLog]
    models: dict[str, Any]
    metrics: dict[str, list[PushMetrics]]
    train_rows: dict[str, int]
    train_seconds: float
    stiffness: np.ndarray


def _free_motion_config(params: Params, base: SimConfig, duration: float) -> SimConfig:
    raw = base.model_dump(mode="json")
    raw["sim"] = dict(raw["sim"], duration=duration)
    raw["estimate"] = dict(raw["estimate"], model_error=params.model_error)
    raw["trajectory"] = {"type": "setpoint"}
    raw["compensation"] = {"source": "observer", "observer": params.observer}
    raw["disturbances"] = []
    return parse_config(raw)


def collect_holds(
    params: Params, base: SimConfig, progress: bool = False, run_offset: int = 0
) -> Dataset:
    """Run the set-point training batch (NDOB compensation, free motion) → its dataset."""
    from phantom_ctrl.trajectories import HoldsTrajectory

    h = params.holds
    built = build(_free_motion_config(params, base, h.duration))
    robot, q_start = built.simulation.plant, built.q0[0]
    n_targets = int(np.ceil(h.duration / (h.approach_time + h.hold_time)))
    joint = h.space == "joint"
    traj = HoldsTrajectory.random(
        q_start if joint else robot.fk(q_start), h.half_range, n_targets, h.approach_time,
        h.hold_time, n_runs=h.n_runs, rng_or_seed=h.seed, space=h.space,
        lower=robot.q_lower if joint else None, upper=robot.q_upper if joint else None)
    sim = replace(built.simulation, trajectory=traj)
    q0 = np.repeat(built.q0, h.n_runs, axis=0)
    log = sim.run(q0, np.zeros_like(q0), progress=progress)
    return Dataset.from_log(log, params.observer, skip_s=params.skip_s, run_offset=run_offset)


def concat(a: Dataset, b: Dataset) -> Dataset:
    """The rows of two datasets (run indices must already be disjoint)."""
    keys = ("X", "y", "tau_int", "tau_ext", "tau_dist", "run", "t")
    parts = {k: np.concatenate([getattr(a, k), getattr(b, k)]) for k in keys}
    qdd = None if a.qdd is None or b.qdd is None else np.concatenate([a.qdd, b.qdd])
    return Dataset(**parts, metadata={"parts": [a.metadata, b.metadata]}, qdd=qdd)


def train_models(
    params: Params, base: SimConfig, progress: bool = False
) -> tuple[dict[str, Any], dict[str, int], float]:
    """Fit the paper's fNN (trajectories) and ours (trajectories + holds).

    Returns:
        Models by condition, training rows by condition, total fit time [s].
    """
    traj = fw.collect_training(params, base, progress)
    both = concat(traj, collect_holds(params, base, progress, run_offset=params.n_train))
    t0 = time.perf_counter()
    paper = make_regressor(params.model).fit(traj.X, traj.y)
    ours: Any = make_regressor(params.model)
    if list(params.features) != ["x", "xdot"]:
        ours = FeatureRegressor(ours, tuple(params.features), params.velocity_scale)
    ours = ours.fit(both.X, both.y)
    seconds = time.perf_counter() - t0
    return ({"fnn_traj": paper, "fnn_both": ours},
            {"fnn_traj": traj.n_rows, "fnn_both": both.n_rows}, seconds)


def stiffness_matrix(base: SimConfig) -> np.ndarray:
    """K_m of the base controller as a (3, 3) matrix [N/m] (derived ones: as built)."""
    from phantom_ctrl.controllers.gains import task_gain

    stiffness = base.controller.stiffness  # type: ignore[attr-defined]  # every controller has K_m
    if stiffness is None:  # derived from the robot at its start posture
        from phantom_ctrl.sim.build import build

        return np.array(build(base).simulation.controller.K)  # type: ignore[attr-defined]
    return np.array(task_gain(np.asarray(stiffness), "controller.stiffness"))


def _human(params: Params) -> Any:
    """One ramp–hold–release profile per push, as a per-run HumanForce."""
    from phantom_ctrl.disturbances import HumanForce

    p = params
    times = np.cumsum([p.t_start, p.t_ramp, p.t_hold, p.t_release])
    peaks = np.stack([np.asarray(u.direction) / np.linalg.norm(u.direction) * u.magnitude
                      for u in p.pushes])
    zero = np.zeros_like(peaks)
    return HumanForce(times, np.stack([zero, peaks, peaks, zero]))


def _check_displacements(params: Params, K: np.ndarray) -> None:
    Kinv = np.linalg.inv(K)
    for i, u in enumerate(params.pushes):
        if np.linalg.norm(u.direction) == 0:
            raise ConfigError(f"params.pushes[{i}].direction must be non-zero")
        d = np.asarray(u.direction) / np.linalg.norm(u.direction)
        if np.linalg.norm(Kinv @ d) * u.magnitude > MAX_DISPLACEMENT_M:
            raise ConfigError(f"params.pushes[{i}]: F/K_m exceeds {MAX_DISPLACEMENT_M} m")


def run_conditions(params: Params, base: SimConfig, models: dict[str, Any]) -> dict[str, RunLog]:
    """Run every condition (one batch, one run per push) and attach F̂_ext."""
    logs: dict[str, RunLog] = {}
    for cond in params.conditions:
        cfg = _free_motion_config(params, base, params.duration)
        if cond != "ndob":
            cfg = replace_compensation(cfg, {"source": "learned"})
        model = models["fnn_both" if cond == "ndob" else cond]
        built = build(cfg, residual_model=model, metadata={
            "config": cfg.model_dump(mode="json"), "condition": cond,
            "pushes": [u.model_dump() for u in params.pushes]})
        sim = replace(built.simulation, disturbances=[_human(params)])
        q0 = np.repeat(built.q0, len(params.pushes), axis=0)
        log = sim.run(q0, np.zeros_like(q0))
        logs[cond] = attach_force_estimate(log, sim.plant, params.force_damping,
                                           params.force_threshold)
    return logs


def replace_compensation(cfg: SimConfig, compensation: dict) -> SimConfig:
    """The config with another compensation section."""
    return parse_config(dict(cfg.model_dump(mode="json"), compensation=compensation))


def hold_windows(params: Params, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Masks (K,) of the hold plateau and of its steady last ``steady_fraction``."""
    on, off = params.t_start + params.t_ramp, params.t_start + params.t_ramp + params.t_hold
    plateau = (t >= on) & (t <= off)
    return plateau, plateau & (t >= off - params.steady_fraction * params.t_hold)


def push_metrics(params: Params, log: RunLog, K: np.ndarray) -> list[PushMetrics]:
    """Steady displacement vs the designed impedance, and F̂ NRMSE, for every push (run)."""
    plateau, steady = hold_windows(params, log.t)
    disp = (log["x"] - log["x_des"])[steady].mean(axis=0)  # (B, 3)
    err = log["F_ext_hat"][plateau] - log["F_ext"][plateau]
    ref = log["F_ext"][plateau]
    nrmse = np.sqrt((err**2).sum(-1).mean(0) / (ref**2).sum(-1).mean(0))
    out = []
    for b, u in enumerate(params.pushes):
        d = np.asarray(u.direction) / np.linalg.norm(u.direction)
        expected = float(d @ np.linalg.solve(K, u.magnitude * d))
        along = float(disp[b] @ d)
        out.append(PushMetrics(d, u.magnitude, 1e3 * expected, along / expected,
                               float(1e3 * np.linalg.norm(disp[b] - along * d)),
                               float(nrmse[b])))
    return out


def run(
    params: Params, base: SimConfig, progress: bool = False, models: dict[str, Any] | None = None
) -> HriResult:
    """Train both models (or reuse ``models``), run the conditions, score every push."""
    K = stiffness_matrix(base)
    _check_displacements(params, K)
    rows: dict[str, int] = {}
    seconds = 0.0
    if models is None:
        models, rows, seconds = train_models(params, base, progress)
    logs = run_conditions(params, base, models)
    metrics = {c: push_metrics(params, log, K) for c, log in logs.items()}
    return HriResult(params, logs, models, metrics, rows, seconds, K)


def _push_name(m: PushMetrics) -> str:
    axis = "xyz"[int(np.argmax(np.abs(m.direction)))]
    sign = "+" if m.direction[np.argmax(np.abs(m.direction))] > 0 else "−"
    return f"{sign}{axis} {m.magnitude_N:.2f} N"


def metrics_table(result: HriResult) -> str:
    """Markdown: per condition and push, displacement ratio, off-axis and F̂ NRMSE."""
    rows = ["| condition | push | F/K_m [mm] | displacement / (F/K_m) [%] | off-axis [mm] | "
            "F̂_ext NRMSE [%] |", "|---|---|---|---|---|---|"]
    for cond, ms in result.metrics.items():
        for m in ms:
            rows.append(f"| {LABELS[cond]} | {_push_name(m)} | {m.expected_mm:.1f} | "
                        f"{100 * m.displacement_ratio:.1f} | {m.off_axis_mm:.2f} | "
                        f"{100 * m.force_nrmse:.1f} |")
    return "\n".join(rows)


def plot(result: HriResult) -> Any:
    """The figure of :mod:`phantom_ctrl.experiments.studies.hri_figure`."""
    from phantom_ctrl.experiments.studies.hri_figure import plot_hri

    return plot_hri(result)


def write(result: HriResult, out: Path, note: str | None = None) -> str:
    """Logs (condition_<c>_push<k>.parquet), models, metrics.json/.md and the figure.

    ``note``: a footnote under the figure (e.g. that it comes from a quick run).
    """
    import joblib

    from phantom_ctrl.io.output import write_metrics
    from phantom_ctrl.viz.plots import save_figure

    for cond, log in result.logs.items():
        for b in range(log.n_runs):
            log.to_parquet(out / f"condition_{cond}_push{b + 1}.parquet", b=b)
    for name, model in result.models.items():
        joblib.dump(model, out / f"model_{name}.joblib")
    table = metrics_table(result)
    write_metrics(out, table, {
        "train_rows": result.train_rows, "train_seconds": result.train_seconds,
        **{c: [m.as_dict() for m in ms] for c, ms in result.metrics.items()}})
    save_figure(plot(result), out / "hri_setpoint.png", note=note)
    return "Set-point HRI (human push, sensorless force):\n" + table


def report_section(result: HriResult) -> str:
    """A markdown section for REPORT.md: what was run, the table, the headline numbers."""
    lines = ["## Beyond the paper: set-point regulation with a human push", "",
             "The robot regulates its start pose with the impedance controller "
             f"(K_m = {np.diag(result.stiffness).tolist()} N/m) while a simulated human "
             "pushes the end effector (ramp–hold–release). Displacement is the mean of "
             f"x − x_d over the last {100 * result.params.steady_fraction:.0f} % of the hold; "
             "F̂_ext = (Jᵀ)⁺(τ̂_NDOB − NN(x, ẋ)) is scored over the whole hold plateau.", ""]
    for cond, ms in result.metrics.items():
        r = np.array([m.displacement_ratio for m in ms])
        f = np.array([m.force_nrmse for m in ms])
        lines.append(f"- {LABELS[cond]}: displacement / (F/K_m) {100 * r.min():.0f}–"
                     f"{100 * r.max():.0f} %, F̂_ext NRMSE {100 * f.min():.1f}–"
                     f"{100 * f.max():.1f} %")
    lines += ["", metrics_table(result), "",
              "Static friction (Table I, Fs ≤ 3.5 mN·m) makes the robot stick short of F/K_m "
              "by up to ≈ Fs/(|J| K_m) ≈ 2 mm, so small pushes (0.05 N → 6.7 mm) show the "
              "largest relative error.", ""]
    return "\n".join(lines)
