"""The collision experiment's reaction run (its figures and table: ``collision_figures``).

The reaction run holds the start pose at rest until the detector is armed (``skip_s``, past
the observer's start-up transient), then runs the figure-eight (blended in from rest) into the
wall, so the wall is first touched while the detector is armed. Without the hold the
figure-eight reaches a wall 10 mm above the start after about 0.4 s: on the Panda
(``skip_s`` = 1.5 s) the arm was already pressed against the wall when the detector was armed,
so it alarmed at that instant, after the force peak.

With ``reaction_motion: approach`` the reference is instead a straight line into the wall
(:class:`Approach`): at ``approach_speed`` to ``approach_overshoot`` past the wall, where it
stays — a clamping collision, in which the arm keeps pushing after the impact. The impact
spike (over within a fraction of the arm-on-wall oscillation period, before any detection)
and the sustained force (from ``impact_window_s`` after the first touch on) are reported
separately, with the force integral [N·s] and the time in contact [s].
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from phantom_ctrl.detection import ReactiveController, Tap, ThresholdDetector
from phantom_ctrl.experiments.studies.collision_figures import plot_delay, plot_roc, table
from phantom_ctrl.trajectories.base import Reference, Trajectory

__all__ = ["Held", "Approach", "reaction_peaks", "plot_roc", "plot_delay", "table",
           "with_sections"]

#: Blend-in time [s] of the figure-eight after the hold (starts at rest, Eq. (9) after it).
RAMP_S = 2.0


def with_sections(base: Any, **sections: Any) -> Any:
    """The SimConfig ``base`` with whole sections replaced (validated again)."""
    from phantom_ctrl.sim.config import parse_config

    raw = base.model_dump(mode="json")
    raw.update(sections)
    return parse_config(raw)


class Held:
    """A trajectory held at its t = 0 sample, at rest, for ``hold`` s, then played from 0."""

    def __init__(self, inner: Trajectory, hold: float):
        self.inner, self.hold = inner, float(hold)

    def sample(self, t: np.ndarray) -> Reference:
        """The inner reference at max(t − hold, 0); zero rate and acceleration during the hold."""
        t = np.asarray(t, dtype=float)
        ref = self.inner.sample(np.maximum(t - self.hold, 0.0))
        moving = (t >= self.hold)[:, None, None]
        return Reference(ref.space, ref.pos, np.where(moving, ref.vel, 0.0),
                         np.where(moving, ref.acc, 0.0))


class Approach:
    """A straight line from x0 along the unit ``direction`` by ``distance`` [m], then at rest.

    Trapezoidal speed: accelerates at ``accel`` [m/s²] to ``speed`` [m/s], cruises, and
    decelerates at ``accel`` to stop at x0 + distance·direction (a triangle if it is short);
    held at x0 for the first ``hold`` s.
    """

    def __init__(self, x0: np.ndarray, direction: np.ndarray, distance: float, speed: float,
                 accel: float, hold: float = 0.0):
        u = np.asarray(direction, dtype=float)
        self.x0, self.u = np.asarray(x0, dtype=float).reshape(3), u / np.linalg.norm(u)
        self.L, self.hold, self.a = float(distance), float(hold), float(accel)
        self.v = min(float(speed), float(np.sqrt(self.a * self.L)))  # peak speed reached
        self.t_acc = self.v / self.a
        self.T = self.t_acc + self.L / self.v  # total motion time [s]

    def _profile(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        a, v, ta, T = self.a, self.v, self.t_acc, self.T
        tau = np.clip(tau, 0.0, T)
        rem = T - tau
        s = np.where(tau < ta, 0.5 * a * tau ** 2,
                     np.where(rem < ta, self.L - 0.5 * a * rem ** 2, v * (tau - 0.5 * ta)))
        sd = np.where(tau < ta, a * tau, np.where(rem < ta, a * rem, v))
        sdd = np.where(tau < ta, a, np.where(rem < ta, -a, 0.0))
        return s, sd, sdd

    def sample(self, t: np.ndarray) -> Reference:
        """Positions (K, 1, 3) [m], velocities [m/s] and accelerations [m/s²] at the times t."""
        tau = np.asarray(t, dtype=float) - self.hold
        s, sd, sdd = self._profile(tau)
        moving = ((tau >= 0.0) & (tau <= self.T))[:, None, None]
        u = self.u[None, None, :]
        return Reference("task", self.x0[None, None, :] + s[:, None, None] * u,
                         np.where(moving, sd[:, None, None] * u, 0.0),
                         np.where(moving, sdd[:, None, None] * u, 0.0))


def _wall_sim(params: Any, base: Any, model: Any, threshold: np.ndarray, react: bool) -> Any:
    from phantom_ctrl.sim.build import build

    ctrl = base.controller.model_dump(mode="json")
    if params.reaction_stiffness is not None:
        ctrl["stiffness"] = params.reaction_stiffness
    duration = params.skip_s + params.reaction_duration  # the hold, then the motion
    free = with_sections(base, sim=dict(base.sim.model_dump(), duration=duration, engine="numpy",
                                log_every=1),
                 estimate=dict(base.estimate.model_dump(), model_error=params.model_error),
                 controller=ctrl, trajectory={"type": "figure_eight", "ramp_time": RAMP_S},
                 compensation={"source": "none"}, disturbances=[])
    # the wall is placed relative to the figure-eight's own start (not the base config's)
    probe = build(free)
    x0 = probe.simulation.plant.fk(probe.q0)[0]
    wall = {"type": "virtual_fixture", "point": (x0 + np.asarray(params.wall_point)).tolist(),
            "normal": params.wall_normal, "stiffness": params.wall_stiffness}
    cfg = with_sections(free, disturbances=[wall])
    built = build(cfg)
    sim = built.simulation
    name = params.observer
    tap = Tap(sim.observers[name])
    det = ThresholdDetector(threshold, cfg.sim.dt, params.hold, params.rearm)
    damping = np.full(sim.plant.nv, params.reaction_damping)
    wrapped = ReactiveController(sim.controller, tap, det, damping, model, enabled=react,
                                 arm_after=params.skip_s)
    if params.reaction_motion == "approach":
        normal = np.asarray(params.wall_normal, dtype=float)
        normal = normal / np.linalg.norm(normal)
        gap = float(-np.asarray(params.wall_point) @ normal)  # start-to-wall distance [m]
        traj: Any = Approach(x0, -normal, gap + params.approach_overshoot, params.approach_speed,
                             params.approach_accel, hold=params.skip_s)
    else:
        traj = Held(sim.trajectory, params.skip_s)
    sim = dataclasses.replace(sim, controller=wrapped, observers={name: tap}, trajectory=traj)
    return sim, built, wrapped


def reaction_peaks(params: Any, base: Any, model: Any, threshold: np.ndarray) -> dict:
    """Peak contact force [N] against the wall with and without the reaction.

    Also the time [s] the wall is first touched (``first_contact_s``, after ``skip_s`` by the
    hold) and the detection time [s] of the reaction run. With ``reaction_motion: approach``,
    per run: the impact peak (within ``impact_window_s`` of the first touch) and the
    sustained peak (after it) [N], the force integral [N·s], the time in contact [s], and the
    end-effector speed at the touch [m/s].
    """
    if params.wall_point is None:
        return {}
    out: dict[str, Any] = {}
    for react in (False, True):
        sim, built, wrapped = _wall_sim(params, base, model, threshold, react)
        log = sim.run(built.q0, built.v0, rng=np.random.default_rng(base.sim.seed))
        key = "with_reaction" if react else "without_reaction"
        F = np.linalg.norm(log["F_contact"][:, 0], axis=1)
        out[f"peak_contact_force_{key}_N"] = float(F.max())
        if params.reaction_motion == "approach":
            out.update(_clamp_metrics(params, log, F, key))
        if not react:
            touch = np.nonzero(F > 0)[0]
            out["first_contact_s"] = float(log.t[touch[0]]) if touch.size else None
        if react:
            out["detection_time_s"] = None if wrapped.detection is None else wrapped.detection.t
    a, b = out["peak_contact_force_without_reaction_N"], out["peak_contact_force_with_reaction_N"]
    out["peak_force_reduction_pct"] = 100.0 * (1.0 - b / a) if a > 0 else None
    if params.reaction_motion == "approach":
        for m in ("impact_peak", "sustained_peak", "force_integral"):
            a = out.get(f"{m}_without_reaction_{_UNIT[m]}")
            b = out.get(f"{m}_with_reaction_{_UNIT[m]}")
            out[f"{m}_reduction_pct"] = 100.0 * (1.0 - b / a) if a else None
    return out


_UNIT = {"impact_peak": "N", "sustained_peak": "N", "force_integral": "Ns"}


def _clamp_metrics(params: Any, log: Any, F: np.ndarray, key: str) -> dict:
    """Impact / sustained peak [N], force integral [N·s], time in contact [s], touch speed."""
    touch = np.nonzero(F > 0)[0]
    if not touch.size:
        return {}
    t, t0 = log.t, log.t[touch[0]]
    dt = float(np.median(np.diff(t)))
    impact = (t >= t0) & (t < t0 + params.impact_window_s)
    after = t >= t0 + params.impact_window_s
    speed = float(np.linalg.norm(log["xdot"][touch[0], 0]))
    return {f"impact_peak_{key}_N": float(F[impact].max()),
            f"sustained_peak_{key}_N": float(F[after].max()) if after.any() else 0.0,
            f"force_integral_{key}_Ns": float(F.sum() * dt),
            f"time_in_contact_{key}_s": float((F > 0).sum() * dt),
            f"touch_speed_{key}_m_s": speed}
