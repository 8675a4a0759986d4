"""Collision detection, isolation and reaction: observer alone vs separated τ̂_ext.

1. Train NN(x, ẋ) ≈ τ_int on free exciting motion (no compensation, internal sources only).
2. Calibrate per-joint thresholds on a separate free run: c_i = max |r_i| (after ``skip_s``).
3. Free-motion test run (false alarms) and a run with ``n_collisions`` random link contacts
   (:mod:`phantom_ctrl.disturbances.collisions`), logged at 1 kHz; each detector (residual
   τ̂_<observer> or τ̂_ext = τ̂ − NN) is swept over threshold multipliers (ROC); at the smallest
   multiplier with zero false alarms it is scored per force level (rate, delay [ms]).
4. Reaction: the figure-eight against a stiff wall with and without the switch to
   gravity compensation + damping on detection (NumPy engine); peak contact force [N].

Link contacts are lowered for the compiled loop on the reference configuration (see
:func:`~phantom_ctrl.sim.lowering.lower_disturbances`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from phantom_ctrl.detection import ThresholdDetector, detect
from phantom_ctrl.detection.scoring import false_alarms_per_min, score_contacts, smallest_reliable
from phantom_ctrl.disturbances.collisions import SiteCfg
from phantom_ctrl.learning.dataset import Dataset
from phantom_ctrl.learning.factory import ModelCfg, make_regressor
from phantom_ctrl.sim.config import SimConfig, parse_config
from phantom_ctrl.sim.run import simulate

__all__ = ["Params", "Result", "run", "write"]


class Params(BaseModel):
    """Collision-detection parameters (durations [s], forces [N], stiffness [N/m])."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    model_error: float = Field(0.1, ge=0, le=1)
    n_train: int = Field(16, ge=1)
    train_duration: float = Field(20.0, gt=0)
    calib_duration: float = Field(120.0, gt=0)
    free_duration: float = Field(600.0, gt=0)
    n_collisions: int = Field(300, ge=1)
    peak_forces: list[float] = Field(default_factory=lambda: [0.5, 1.0, 2.0, 4.0], min_length=1)
    contact_duration: tuple[float, float] = (0.02, 0.2)
    gap: tuple[float, float] = (0.8, 1.2)
    sites: list[SiteCfg] = Field(min_length=1)
    hold: float = Field(0.002, ge=0)
    rearm: float = Field(0.2, ge=0)
    multipliers: list[float] = Field(default_factory=lambda: [
        0.6, 0.8, 0.9, 1.0, 1.1, 1.25, 1.5, 2.0, 3.0], min_length=1)
    skip_s: float = Field(1.5, ge=0)
    seed: int = Field(0, ge=0)
    observer: str = "ndob"
    model: ModelCfg = Field(default_factory=ModelCfg)
    wall_point: list[float] | None = None
    wall_normal: list[float] = Field(default_factory=lambda: [0.0, -1.0, 0.0])
    wall_stiffness: float = Field(20000.0, gt=0)
    reaction_stiffness: float | None = None
    reaction_duration: float = Field(3.0, gt=0)
    reaction_damping: float = Field(0.05, ge=0)


@dataclass(frozen=True)
class Result:
    """Per detector metrics, ROC points and the reaction peaks."""

    params: Params
    metrics: dict[str, Any]
    roc: dict[str, list[tuple[float, float, float]]]
    reaction: dict[str, float] = field(default_factory=dict)


def _with(base: SimConfig, **sections: Any) -> SimConfig:
    raw = base.model_dump(mode="json")
    raw.update(sections)
    return parse_config(raw)


def _free(params: Params, base: SimConfig, n_runs: int, seed: int, duration: float,
          disturbances: list | None = None, log_every: int = 1) -> SimConfig:
    tr: Any = base.trajectory
    traj = tr.model_dump(mode="json") if tr.type == "exciting" else {}
    traj.update(type="exciting", n_runs=n_runs, seed=seed)
    return _with(base, sim=dict(base.sim.model_dump(), duration=duration, log_every=log_every),
                 estimate=dict(base.estimate.model_dump(), model_error=params.model_error),
                 trajectory=traj, compensation={"source": "none"},
                 disturbances=disturbances or [])


def _train(params: Params, base: SimConfig) -> Any:
    log = simulate(_free(params, base, params.n_train, params.seed, params.train_duration,
                         log_every=10))
    data = Dataset.from_log(log, params.observer, skip_s=params.skip_s)
    model = make_regressor(params.model)
    model.fit(data.X, data.y)
    return model


def _residuals(log: Any, observer: str, skip_s: float) -> tuple[np.ndarray, dict]:
    keep = log.t >= skip_s
    return log.t[keep], {"observer": log[f"tau_hat_{observer}"][keep, 0],
                         "separated": log["tau_ext_hat"][keep, 0]}


def _collisions(params: Params) -> dict:
    return {"type": "collisions", "sites": [s.model_dump() for s in params.sites],
            "count": params.n_collisions, "start": params.skip_s + 0.5,
            "gap": list(params.gap), "duration": list(params.contact_duration),
            "peak_force": params.peak_forces, "seed": params.seed + 3000}


def _levels(params: Params, contacts: Any, s: Any, links: tuple) -> dict:
    peaks = np.array([c.peak_N for c in contacts])
    true_link = np.array([links[c.site] for c in contacts])
    out = {}
    for P in sorted(set(params.peak_forces)):
        sel = peaks == P
        d = s.delay_s[sel & s.detected] * 1e3
        out[f"{P:g} N"] = {
            "n": int(sel.sum()), "detection_rate": float(s.detected[sel].mean()),
            "median_delay_ms": float(np.median(d)) if d.size else None,
            "p95_delay_ms": float(np.percentile(d, 95)) if d.size else None}
    det = s.detected
    iso = float((s.isolated[det] == true_link[det]).mean()) if det.any() else None
    return {"levels": out, "isolation_accuracy": iso,
            "isolation_by_link": {int(k): float((s.isolated[det & (true_link == k)] == k).mean())
                                  for k in np.unique(true_link[det])}}


def _score(params: Params, name: str, base_c: np.ndarray, free: tuple, hits: tuple,
           dt: float, coll: Any) -> tuple[dict, list]:
    roc, chosen = [], None
    for m in params.multipliers:
        det = ThresholdDetector(m * base_c, dt, params.hold, params.rearm)
        fa = false_alarms_per_min(detect(det, *free), free[0][-1] - free[0][0])
        alarms = detect(det, *hits)
        s = score_contacts(coll.contacts, alarms, hits[0], hits[1], m * base_c)
        roc.append((m, fa, float(s.detected.mean())))
        if fa == 0 and chosen is None:
            chosen = (m, s, alarms)
    if chosen is None:
        return {"false_alarms_per_min_at_largest": roc[-1][1], "zero_false_alarm": False}, roc
    m, s, _ = chosen
    lv = _levels(params, coll.contacts, s, coll.links)
    rates = np.array([v["detection_rate"] for v in lv["levels"].values()])
    return {"threshold_multiplier": m, "threshold_Nm": (m * base_c).tolist(),
            "false_alarms_per_min": 0.0, "zero_false_alarm": True,
            "smallest_force_95pct_N": smallest_reliable(np.array(sorted(set(
                params.peak_forces))), rates), **lv}, roc


def run(params: Params, base: SimConfig, progress: bool = False) -> Result:
    """Train, calibrate, score every detector, run the reaction."""
    from phantom_ctrl.sim.build import build

    model = _train(params, base)
    calib = simulate(_free(params, base, 1, params.seed + 1000, params.calib_duration), model)
    free = simulate(_free(params, base, 1, params.seed + 2000, params.free_duration), model)
    hit_cfg = _free(params, base, 1, params.seed + 4000,
                    params.skip_s + 1.0 + params.n_collisions * (params.gap[1] + 0.2),
                    [_collisions(params)])
    coll = build(hit_cfg).simulation.disturbances[0]
    hits = simulate(hit_cfg, model)
    tc, rc = _residuals(calib, params.observer, params.skip_s)
    tf, rf = _residuals(free, params.observer, params.skip_s)
    th, rh = _residuals(hits, params.observer, params.skip_s)
    dt = base.sim.dt
    metrics, roc = {}, {}
    for name in rc:
        base_c = np.abs(rc[name]).max(axis=0)
        metrics[name], roc[name] = _score(params, name, base_c, (tf, rf[name]),
                                          (th, rh[name]), dt, coll)
    from phantom_ctrl.experiments.collision_reaction import reaction_peaks

    sep = metrics["separated"]
    reaction = reaction_peaks(params, base, model, np.array(sep["threshold_Nm"])) if sep.get(
        "zero_false_alarm") else {}
    return Result(params, metrics, roc, reaction)


def write(result: Result, out: Path) -> str:
    """metrics.json / metrics.md, roc.png and delay_vs_force.png."""
    from phantom_ctrl.experiments.collision_reaction import plot_delay, plot_roc, table
    from phantom_ctrl.sim.output import write_metrics
    from phantom_ctrl.viz.plots import save_figure

    text = table(result)
    write_metrics(out, text, {"detectors": result.metrics, "reaction": result.reaction,
                              "roc": {k: [{"multiplier": m, "false_alarms_per_min": f,
                                           "detection_rate": d} for m, f, d in v]
                                      for k, v in result.roc.items()}})
    save_figure(plot_roc(result), out / "roc.png")
    save_figure(plot_delay(result), out / "delay_vs_force.png")
    return text
