"""Collision detection, isolation and reaction: observer alone vs separated τ̂_ext.

1. Train NN(x, ẋ) ≈ τ_int on free exciting motion (no compensation, internal sources only).
2. Calibrate per-joint thresholds on a separate free run: c_i = max |r_i| (after ``skip_s``).
3. Free-motion test run (false alarms) and a run with ``n_collisions`` random link contacts
   (:mod:`phantom_ctrl.disturbances.collisions`), logged at 1 kHz; each detector (residual
   τ̂_<observer> or τ̂_ext = τ̂ − NN) is swept over threshold multipliers (ROC); at the smallest
   multiplier with zero false alarms it is scored per force level (rate, delay [ms]) and the
   contact link is isolated over the alarm episode, a joint counting as significant above its
   largest contact-free residual (the calibrated c_i, whatever the detection multiplier):
   by the last significant joint, and (robots with collision geometry) by fitting a point
   force on candidate points of the link surfaces (``isolation: contact_fit``, see
   :mod:`phantom_ctrl.detection.isolation`); both rules are scored, ``isolation_accuracy``
   is the one in use.
4. Reaction: the figure-eight against a stiff wall with and without the switch to
   gravity compensation + damping on detection (NumPy engine); peak contact force [N].

A third detector, ``std_scaled``, thresholds |τ̂_ext,i| at c_i·σ_i(t) with σ the network's
predictive std [N·m] (the log's ``tau_nn_std``), c calibrated as max |τ̂_ext,i| / σ_i.

The collision runs use ``lowering: reference`` by default (the compiled loop; J_site on the
reference configuration, see :mod:`phantom_ctrl.disturbances.collisions`), or ``exact`` (the
true configuration, NumPy engine); ``metrics.json`` reports the measured error of the lowering
against J_site at the logged true configuration (``contact_lowering_error``, median / max per
contact [%] of the peak contact torque; 0 for ``exact``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from phantom_ctrl.detection import ThresholdDetector, detect
from phantom_ctrl.detection.isolation import ContactFit
from phantom_ctrl.detection.scoring import false_alarms_per_min, score_contacts, smallest_reliable
from phantom_ctrl.disturbances.collisions import SiteCfg, lowering_error
from phantom_ctrl.errors import ConfigError, ModelError
from phantom_ctrl.experiments.studies.collision_reaction import with_sections
from phantom_ctrl.learning.dataset import Dataset
from phantom_ctrl.learning.factory import ModelCfg, make_regressor
from phantom_ctrl.sim.config import SimConfig
from phantom_ctrl.sim.run import simulate

__all__ = ["Params", "Result", "run", "write", "QUICK"]

#: Small sizes for ``reproduce --quick``, the notebook and the tests (about 10 s).
QUICK = {"n_train": 6, "train_duration": 8.0, "calib_duration": 20.0, "free_duration": 20.0,
         "n_collisions": 30, "reaction_duration": 1.5}


class SurfaceSites(BaseModel):
    """Contact sites drawn on the links' collision surfaces (seeded), with their normals."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    links: list[int] = Field(min_length=1)  # 1-based links
    per_link: int = Field(5, ge=1, le=1000)
    seed: int = Field(0, ge=0)
    min_axis_distance: float = Field(0.0, ge=0)  # from the link's own joint axis [m]


class Params(BaseModel):
    """Collision-detection parameters (durations [s], forces [N], stiffness [N/m])."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    model_error: float = Field(0.1, ge=0, le=1)
    n_train: int = Field(16, ge=1)
    train_duration: float = Field(20.0, gt=0)
    # the training runs' exciting half-range [rad] (None: the trajectory's): a wider one puts
    # the calibration, free and contact motions inside the training domain
    train_half_range: float | None = Field(None, gt=0)
    calib_duration: float = Field(120.0, gt=0)
    free_duration: float = Field(600.0, gt=0)
    n_collisions: int = Field(300, ge=1)
    peak_forces: list[float] = Field(default_factory=lambda: [0.5, 1.0, 2.0, 4.0], min_length=1)
    contact_duration: tuple[float, float] = (0.02, 0.2)
    gap: tuple[float, float] = (0.8, 1.2)
    sites: list[SiteCfg] = Field(default_factory=list)
    surface_sites: SurfaceSites | None = None
    # half-angle [°] of the cone about the inward normal that surface-site pushes lie in
    push_cone_deg: float = Field(90.0, gt=0, le=90)
    # isolation rule scored as isolation_accuracy; auto: contact_fit if the robot has
    # collision geometry, else last_joint (both are reported where both exist)
    isolation: Literal["auto", "last_joint", "contact_fit"] = "auto"
    fit_per_link: int = Field(300, ge=1, le=20_000)  # candidate points per link
    fit_seed: int = Field(1, ge=0)  # seed of the candidates (not the contact sites')
    fit_unilateral: bool = False  # fitted force pushes into the surface (F·n_out <= 0)
    fit_window: int = Field(0, ge=0)  # samples either side of the episode's peak
    # contact torques of the contact run: on the reference configuration (compiled loop) or
    # at the true one (exact: the NumPy engine, slower)
    lowering: Literal["reference", "exact"] = "reference"
    hold: float = Field(0.002, ge=0)
    rearm: float = Field(0.2, ge=0)
    multipliers: list[float] = Field(default_factory=lambda: [
        0.6, 0.8, 0.9, 1.0, 1.1, 1.25, 1.5, 2.0, 3.0], min_length=1)
    skip_s: float = Field(1.5, ge=0)
    segment_s: float = Field(20.0, gt=0)  # free motion: distinct trajectories of this length [s]
    seed: int = Field(0, ge=0)
    observer: str = "ndob"
    model: ModelCfg = Field(default_factory=ModelCfg)
    wall_point: list[float] | None = None
    wall_normal: list[float] = Field(default_factory=lambda: [0.0, -1.0, 0.0])
    wall_stiffness: float = Field(20000.0, gt=0)
    reaction_stiffness: float | None = None
    reaction_duration: float = Field(3.0, gt=0)  # after the hold of skip_s [s]
    reaction_damping: float = Field(0.05, ge=0)
    # the reaction run's reference: the figure-eight, or a straight approach into the wall
    reaction_motion: Literal["figure_eight", "approach"] = "figure_eight"
    approach_speed: float = Field(0.25, gt=0)  # cruise speed of the approach [m/s]
    approach_accel: float = Field(2.0, gt=0)  # its acceleration [m/s²]
    approach_overshoot: float = Field(0.03, ge=0)  # the reference's end past the wall [m]
    impact_window_s: float = Field(0.1, gt=0)  # after the first touch: the impact [s]

    @model_validator(mode="after")
    def _one_site_source(self) -> Params:
        if bool(self.sites) == (self.surface_sites is not None):
            raise ValueError("give either sites (a list) or surface_sites, not both or neither")
        return self


@dataclass(frozen=True)
class Result:
    """Per detector metrics, ROC points and the reaction peaks."""

    params: Params
    metrics: dict[str, Any]
    roc: dict[str, list[tuple[float, float, float]]]
    reaction: dict[str, float] = field(default_factory=dict)
    lowering: dict[str, Any] = field(default_factory=dict)


def _free(params: Params, base: SimConfig, n_runs: int, seed: int, duration: float,
          disturbances: list | None = None, log_every: int = 1) -> SimConfig:
    tr: Any = base.trajectory
    traj = tr.model_dump(mode="json") if tr.type == "exciting" else {}
    traj.update(type="exciting", n_runs=n_runs, seed=seed)
    sim = dict(base.sim.model_dump(), duration=duration, log_every=log_every)
    return with_sections(base, sim=sim,
                         estimate=dict(base.estimate.model_dump(), model_error=params.model_error),
                         trajectory=traj, compensation={"source": "none"},
                         disturbances=disturbances or [])


def _train_config(params: Params, base: SimConfig) -> SimConfig:
    """The training batch: ``n_train`` exciting runs (``train_half_range`` if given)."""
    cfg = _free(params, base, params.n_train, params.seed, params.train_duration, log_every=10)
    if params.train_half_range is None:
        return cfg
    tr: Any = cfg.trajectory
    traj = dict(tr.model_dump(mode="json"), half_range=params.train_half_range)
    return with_sections(cfg, trajectory=traj)


def _train(params: Params, base: SimConfig) -> Any:
    log = simulate(_train_config(params, base))
    data = Dataset.from_log(log, params.observer, skip_s=params.skip_s)
    model = make_regressor(params.model)
    model.fit(data.X, data.y)
    return model


def _residuals(log: Any, observer: str, skip_s: float) -> tuple[np.ndarray, dict, dict]:
    """Per detector: the residual (T, B, n) [N·m] and the threshold scale (T, B, n) or None."""
    keep = log.t >= skip_s
    r = {"observer": log[f"tau_hat_{observer}"][keep], "separated": log["tau_ext_hat"][keep]}
    scale: dict[str, np.ndarray | None] = {"observer": None, "separated": None}
    if "tau_nn_std" in log.signals:  # the network's predictive std [N·m]
        r["std_scaled"], scale["std_scaled"] = r["separated"], log["tau_nn_std"][keep]
    return log.t[keep], r, scale


def _runs(t: np.ndarray, r: np.ndarray, scale: np.ndarray | None) -> list[tuple]:
    """The (t, r (T, n), scale) of each run b of a batch log."""
    return [(t, r[:, b], None if scale is None else scale[:, b]) for b in range(r.shape[1])]


def _motion(params: Params, base: SimConfig, seed: int, duration: float, model: Any) -> Any:
    """Free motion of ``duration`` [s] as a batch of distinct trajectories of ``segment_s``.

    One exciting trajectory repeats with its period (1 / base_frequency), so a long single
    run counts the same few residual spikes over and over; distinct trajectories sample the
    motion, and the zero-false-alarm threshold then holds on motions it was not set on.
    """
    n_runs = max(1, int(np.ceil(duration / params.segment_s - 1e-9)))
    seg = min(params.segment_s, duration)
    return simulate(_free(params, base, n_runs, seed, params.skip_s + seg), model)


def _sites(params: Params, robot: Any = None) -> list[dict]:
    """The contact sites: the listed ones, or points drawn on the link surfaces."""
    if params.surface_sites is None:
        return [s.model_dump() for s in params.sites]
    from phantom_ctrl.model.surface import sample_surface

    ss = params.surface_sites
    pts = sample_surface(robot, ss.per_link, ss.seed, ss.links, ss.min_axis_distance)
    return [{"frame": f, "offset": o.tolist(), "normal": (n / np.linalg.norm(n)).tolist()}
            for f, o, n in zip(pts.frames, pts.offsets, pts.normals, strict=True)]


def _collisions(params: Params, robot: Any = None) -> dict:
    return {"type": "collisions", "sites": _sites(params, robot),
            "count": params.n_collisions, "start": params.skip_s + 0.5,
            "gap": list(params.gap), "duration": list(params.contact_duration),
            "peak_force": params.peak_forces, "seed": params.seed + 3000,
            "lowering": params.lowering, "push_cone_deg": params.push_cone_deg}


def _contact_fit(params: Params, robot: Any) -> ContactFit | None:
    """The contact-point isolation on the robot's surfaces (None: no collision geometry)."""
    if params.isolation == "last_joint":
        return None
    try:
        return ContactFit(robot, params.fit_per_link, params.fit_seed,
                          unilateral=params.fit_unilateral)
    except ModelError as exc:
        if params.isolation == "contact_fit":
            raise ConfigError(f"params.isolation: contact_fit needs collision geometry: {exc}"
                              ) from None
        return None


def _levels(params: Params, contacts: Any, s: Any, links: tuple, rule: str) -> dict:
    peaks = np.array([c.peak_N for c in contacts])
    true_link = np.array([links[c.site] for c in contacts])
    out = {}
    for P in sorted(set(params.peak_forces)):
        sel = peaks == P
        if not sel.any():
            continue
        d = s.delay_s[sel & s.detected] * 1e3
        out[f"{P:g} N"] = {
            "n": int(sel.sum()), "detection_rate": float(s.detected[sel].mean()),
            "median_delay_ms": float(np.median(d)) if d.size else None,
            "p95_delay_ms": float(np.percentile(d, 95)) if d.size else None,
            "missed_masked": int(s.masked[sel].sum()), "missed_weak": int(s.weak[sel].sum())}
    det = s.detected
    both = det & s.isolable if s.isolable is not None else det
    rules = {"last_joint": s.isolated}
    if s.isolated_fit is not None:
        rules["contact_fit"] = s.isolated_fit
    by_rule = {}
    for name, isolated in rules.items():
        ok = isolated == true_link
        by_rule[name] = {
            "accuracy": float(ok[det].mean()) if det.any() else None,
            "accuracy_isolable": float(ok[both].mean()) if both.any() else None,
            "by_link": {int(k): float(ok[det & (true_link == k)].mean())
                        for k in np.unique(true_link[det])}}
    ok = rules[rule] == true_link
    for key, v in out.items():
        sel = np.isclose(peaks, float(key.split()[0])) & det
        v["isolation_accuracy"] = float(ok[sel].mean()) if sel.any() else None
    use = by_rule[rule]
    return {"levels": out, "isolation_rule": rule, "isolation_accuracy": use["accuracy"],
            "isolation_accuracy_isolable": use["accuracy_isolable"],
            "isolable_fraction": None if s.isolable is None else float(s.isolable[det].mean()),
            "isolation_by_link": use["by_link"], "isolation_by_rule": by_rule}


def _unmatched(alarms: list, contacts: Any, late_s: float = 0.1) -> int:
    """Alarms of the contact run outside every contact (from t0 to its end + ``late_s``)."""
    t0 = np.array([c.t0 for c in contacts])
    t1 = t0 + np.array([c.duration for c in contacts]) + late_s
    return sum(not np.any((a.t >= t0) & (a.t <= t1)) for a in alarms)


def _score(params: Params, c0: np.ndarray, free: list, hits: tuple, dt: float, coll: Any,
           tau_true: np.ndarray, q_hits: np.ndarray | None = None,
           fit: ContactFit | None = None) -> tuple[dict, list]:
    """Sweep the multipliers of the base thresholds c0; score at the first with 0 alarms.

    ``free`` is the (t, r, scale) of each free-motion run, ``hits`` that of the collision run;
    ``q_hits`` (T, n) [rad] its measured configurations, for the contact-point fit ``fit``.
    """
    roc, chosen = [], None
    span = sum(f[0][-1] - f[0][0] for f in free)
    for m in params.multipliers:
        det = ThresholdDetector(m * c0, dt, params.hold, params.rearm)
        fa = false_alarms_per_min([a for f in free for a in detect(det, *f)], span)
        alarms = detect(det, *hits)
        c_t = m * c0 if hits[2] is None else m * c0 * hits[2]
        # isolation: a joint is significant over its largest contact-free residual (c0)
        first = fa == 0 and chosen is None  # the contact fit only where it is scored
        s = score_contacts(coll.contacts, alarms, hits[0], hits[1], c_t,
                           armed=det.armed(hits[1], hits[2]), tau_true=tau_true,
                           links=coll.links, significance=c_t / m,
                           fit=fit if first else None, q=q_hits,
                           fit_window=params.fit_window)
        roc.append((m, fa, float(s.detected.mean())))
        if first:
            chosen = (m, s, _unmatched(alarms, coll.contacts) * 60.0 / (hits[0][-1] - hits[0][0]))
    if chosen is None:
        return {"false_alarms_per_min_at_largest": roc[-1][1], "zero_false_alarm": False}, roc
    m, s, fa_hits = chosen
    lv = _levels(params, coll.contacts, s, coll.links,
                 "last_joint" if fit is None else "contact_fit")
    levels = np.array([float(k.split()[0]) for k in lv["levels"]])
    rates = np.array([v["detection_rate"] for v in lv["levels"].values()])
    return {"threshold_multiplier": m, "threshold_Nm": (m * c0).tolist(),
            "threshold_scaled_by_std": hits[2] is not None,
            "false_alarms_per_min": 0.0, "zero_false_alarm": True,
            "false_alarms_per_min_contact_run": fa_hits,
            "smallest_force_95pct_N": smallest_reliable(levels, rates), **lv}, roc


def run(params: Params, base: SimConfig, progress: bool = False) -> Result:
    """Train, calibrate, score every detector, run the reaction."""
    from phantom_ctrl.sim.build import build, load_robot_cfg

    robot = load_robot_cfg(base.robot.model_copy(update={"backend": "pinocchio"}))
    fit = _contact_fit(params, robot)
    model = _train(params, base)
    calib = _motion(params, base, params.seed + 1000, params.calib_duration, model)
    free = _motion(params, base, params.seed + 2000, params.free_duration, model)
    hit_cfg = _free(params, base, 1, params.seed + 4000,
                    params.skip_s + 1.0 + params.n_collisions * (params.gap[1] + 0.2),
                    [_collisions(params, robot)])
    coll = build(hit_cfg).simulation.disturbances[0]
    hits = simulate(hit_cfg, model)
    tc, rc, sc = _residuals(calib, params.observer, params.skip_s)
    tf, rf, sf = _residuals(free, params.observer, params.skip_s)
    th, rh, sh = _residuals(hits, params.observer, params.skip_s)
    rh = {k: v[:, 0] for k, v in rh.items()}
    sh = {k: None if v is None else v[:, 0] for k, v in sh.items()}
    tau_true = hits["tau_ext"][hits.t >= params.skip_s, 0]
    q_hits = hits["q"][hits.t >= params.skip_s, 0]  # measured joint positions [rad]
    err = lowering_error(coll,  # type: ignore[arg-type]  # the Collisions source
                         hits.t, hits["q"][:, 0], hits["tau_ext"][:, 0])
    metrics, roc = {}, {}
    for name in rc:  # base thresholds: the largest contact-free |r| (or |r| / std), all runs
        c0 = np.abs(rc[name] if sc[name] is None else rc[name] / sc[name]).max(axis=(0, 1))
        metrics[name], roc[name] = _score(params, c0, _runs(tf, rf[name], sf[name]),
                                          (th, rh[name], sh[name]), base.sim.dt, coll, tau_true,
                                          q_hits, fit)
    from phantom_ctrl.experiments.studies.collision_reaction import reaction_peaks

    sep = metrics["separated"]
    reaction = reaction_peaks(params, base, model, np.array(sep["threshold_Nm"])) if sep.get(
        "zero_false_alarm") else {}
    lowering = {"lowering": params.lowering, "median_pct": float(100 * np.nanmedian(err)),
                "max_pct": float(100 * np.nanmax(err))}
    return Result(params, metrics, roc, reaction, lowering)


def write(result: Result, out: Path, note: str | None = None) -> str:
    """metrics.json / metrics.md, roc.png and delay_vs_force.png (``note``: their footnote)."""
    from phantom_ctrl.experiments.studies.collision_figures import plot_delay, plot_roc, table
    from phantom_ctrl.io.output import write_metrics
    from phantom_ctrl.viz.plots import save_figure

    text = table(result)
    write_metrics(out, text, {"detectors": result.metrics, "reaction": result.reaction,
                              "contact_lowering_error": result.lowering,
                              "roc": {k: [{"multiplier": m, "false_alarms_per_min": f,
                                           "detection_rate": d} for m, f, d in v]
                                      for k, v in result.roc.items()}})
    save_figure(plot_roc(result), out / "roc.png", note=note)
    save_figure(plot_delay(result), out / "delay_vs_force.png", note=note)
    return text
