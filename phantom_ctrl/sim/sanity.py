"""Sanity warnings on a finished run: scenarios that ran but make little physical sense.

Each check gives one line (units in it) that the CLI prints on stderr and writes into
``metrics.json`` under ``warnings``. A warning never stops a run: the run is valid, its
result may not mean what the config's author thinks. The warnings of the checks before the
first period (:mod:`phantom_ctrl.sim.checks`) come first:

- the start pose is near-singular: the smallest singular value of the translational task
  Jacobian at ``q0`` is below :data:`SINGULAR_SIGMA_M` (or the controller's damping; far
  below it the run is refused before it starts);
- the reference may leave the joint limits or the workspace (predicted before the run);

then those of the finished run:

- the reference leaves the reachable workspace: with no external force acting, the task
  error peaks above :data:`TRACKING_PEAK_MM`;
- the null-space posture drifts: a redundant robot on a task-space path moves a joint more
  than :data:`NULL_SPACE_DRIFT_RAD` peak to peak;
- the learned model is evaluated outside its domain: the logged inputs ``[x, ẋ]`` leave the
  range it was trained on (models that record it, e.g. ``x_map_`` of the Bayesian network).
"""

from __future__ import annotations

import sys
from typing import Any

import numpy as np

from phantom_ctrl.io.log import RunLog

__all__ = ["SINGULAR_SIGMA_M", "TRACKING_PEAK_MM", "NULL_SPACE_DRIFT_RAD", "sanity_warnings",
           "experiment_warnings", "print_warnings"]

#: σ_min of the translational Jacobian below which a pose counts as near-singular [m].
SINGULAR_SIGMA_M = 0.01
#: Peak task error with no external force above which the path is taken as unreachable [mm].
TRACKING_PEAK_MM = 10.0
#: Peak-to-peak joint motion of a redundant robot on a task path counted as drift [rad].
NULL_SPACE_DRIFT_RAD = 1.0
#: Share of samples outside the learned model's training range that is reported [-].
DOMAIN_SHARE = 0.01


def singular_start(robot: Any, q0: np.ndarray) -> str | None:
    """A line if the start pose is near-singular (σ_min of the translational J at q0)."""
    J = np.asarray(robot.jacobian(np.asarray(q0)))[..., :3, :]
    sigma = np.linalg.svd(J.reshape(-1, J.shape[-2], J.shape[-1]), compute_uv=False).min()
    if sigma >= SINGULAR_SIGMA_M:
        return None
    return (f"the start pose is near-singular: smallest singular value of J is {sigma:.4f} m "
            f"(< {SINGULAR_SIGMA_M} m); set robot.q0 away from the singularity")


def _free(log: RunLog) -> np.ndarray:
    """Samples (K, B) at which no external force or torque acts."""
    quiet = np.ones(log["x"].shape[:2], dtype=bool)
    for name in ("F_ext", "F_contact", "tau_ext"):
        if name in log.signals:
            quiet &= np.all(np.abs(log[name]) < 1e-12, axis=2)
    return quiet


def unreachable_path(log: RunLog) -> str | None:
    """A line if the task error peaks above the threshold while no external force acts."""
    err_mm = 1e3 * np.linalg.norm(log["x"] - log["x_des"], axis=2)
    err_mm = np.where(_free(log), err_mm, 0.0)
    peak = float(err_mm.max()) if err_mm.size else 0.0
    if peak <= TRACKING_PEAK_MM:
        return None
    return (f"the reference may leave the reachable workspace: task error peaks at "
            f"{peak:.1f} mm with no external force (> {TRACKING_PEAK_MM} mm)")


def null_space_drift(log: RunLog, n_task: int = 3) -> str | None:
    """A line if a redundant robot moves a joint more than the threshold peak to peak."""
    q = log["q"]
    if q.shape[2] <= n_task:
        return None
    span = np.ptp(q, axis=0).max(axis=0)  # per joint, worst run
    j = int(np.argmax(span))
    if span[j] <= NULL_SPACE_DRIFT_RAD:
        return None
    return (f"the null-space posture drifts: joint {j + 1} moves {span[j]:.2f} rad peak to "
            f"peak (> {NULL_SPACE_DRIFT_RAD} rad) on a task-space path")


def _input_range(model: Any) -> tuple[np.ndarray, np.ndarray] | None:
    x_map = getattr(model, "x_map_", None)
    if x_map is None and hasattr(model, "steps"):
        x_map = getattr(model.steps[-1][1], "x_map_", None)
    if x_map is None:
        return None
    return x_map.offset - x_map.gain, x_map.offset + x_map.gain


def outside_domain(log: RunLog, model: Any) -> str | None:
    """A line if the logged ``[x, ẋ]`` leave the learned model's training range."""
    bounds = None if model is None else _input_range(model)
    if bounds is None:
        return None
    X = np.concatenate([log["x"], log["xdot"]], axis=2)
    lo, hi = bounds
    if X.shape[2] != lo.shape[0]:
        return None
    share = float(np.mean(np.any((X < lo) | (X > hi), axis=2)))
    if share <= DOMAIN_SHARE:
        return None
    return (f"the learned model is used outside its training domain: {100 * share:.1f} % of "
            f"the samples leave the trained range of [x, xdot]")


def sanity_warnings(built: Any, log: RunLog) -> list[str]:
    """Every warning that applies to a finished run of ``built`` (a :class:`Built`)."""
    sim = built.simulation
    found = [*built.warnings, unreachable_path(log), outside_domain(log, sim.residual_model)]
    if sim.trajectory.sample(np.zeros(1)).space == "task":
        found.append(null_space_drift(log))
    return [w for w in found if w is not None]


def experiment_warnings(base: Any, result: Any) -> list[str]:
    """The warnings that apply to an experiment, after it ran.

    Its base config's start pose, and for an experiment with test logs (``result.tests``)
    each test's path and learned-model domain, prefixed by the test's name.
    """
    from phantom_ctrl.learning.separation import std_model
    from phantom_ctrl.sim.build import build

    found: list[str | None] = list(build(base).warnings)
    tests = getattr(result, "tests", None)
    if isinstance(tests, dict):
        model = getattr(result, "model", None)
        if model is not None and std_model(model) is not None:
            model = None  # its std's out-of-domain line is printed by the experiment itself
        for name, log in tests.items():
            if not isinstance(log, RunLog):
                continue
            for w in (unreachable_path(log), outside_domain(log, model)):
                found.append(None if w is None else f"{name}: {w}")
    return [w for w in found if w is not None]


def print_warnings(warnings: list[str]) -> None:
    """Print each warning as one ``warning: …`` line on stderr."""
    for w in warnings:
        print(f"warning: {w}", file=sys.stderr)
