"""Checks before the first period, on the built system: refuse what cannot run, say why.

:func:`run_checks` runs, in this order, on a built :class:`~phantom_ctrl.sim.engine.Simulation`
and its initial state:

1. the start posture's conditioning for the task frame (:mod:`.conditioning`);
2. every observer's discretisation at sim.dt (:mod:`.observers`);
3. the plant step's discrete stability with the controller's stiffness and damping
   (:mod:`.stability`);
4. the reference against the joint limits and the workspace (:mod:`.reference`).

Each gives a :class:`Finding`. An error is raised at once, one line naming the cause and the
remedy (a ConfigError or GainError: the CLI's exit status 2, nothing written); warnings are
printed after the run and listed in ``metrics.json``; and a run that diverges anyway reports
the finding closest to failing (:meth:`PreflightReport.divergence_note`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from phantom_ctrl.errors import ConfigError, GainError
from phantom_ctrl.sim.checks.conditioning import start_conditioning
from phantom_ctrl.sim.checks.observers import observer_findings
from phantom_ctrl.sim.checks.reference import reference_finding
from phantom_ctrl.sim.checks.report import Finding, PreflightReport
from phantom_ctrl.sim.checks.stability import plant_step

__all__ = ["Finding", "PreflightReport", "check_start", "run_checks"]


def _raise(finding: Finding, kind: type[Exception]) -> Finding:
    if finding.level == "error":
        raise kind(finding.message)
    return finding


def _worst_step(sim: Any, true: Any, est_M: np.ndarray) -> Finding | None:
    """The plant-step finding of the run with the smallest gain margin."""
    found = [f for f in (plant_step(sim, np.asarray(true.M[b]), np.asarray(true.J[b]), est_M[b])
                         for b in range(est_M.shape[0])) if f is not None]
    return min(found, key=lambda f: f.ratio) if found else None


def check_start(robot: Any, controller: Any, q0: np.ndarray, q0_given: bool = False) -> Finding:
    """The start posture's conditioning (check 1), before the controller is built.

    Args:
        robot: The robot.
        controller: The controller or its config section (its ``singular_damping``).
        q0: Start postures (B, n) [rad].
        q0_given: Whether ``robot.q0`` set them (the remedy named).

    Raises:
        ConfigError: A singular start posture.
    """
    return _raise(start_conditioning(robot, controller, q0, q0_given), ConfigError)


def run_checks(sim: Any, q0: np.ndarray, v0: np.ndarray, q0_given: bool = False,
               start: Finding | None = None) -> PreflightReport:
    """Run every check on a built simulation from its initial state (B, n).

    Args:
        sim: The built simulation.
        q0: Initial joint positions (B, n) [rad].
        v0: Initial joint velocities (B, n) [rad/s].
        q0_given: Whether ``robot.q0`` set the start posture (the remedy named).
        start: The start posture's finding if :func:`check_start` ran already.

    Raises:
        ConfigError: A singular start posture, a joint-space reference leaving the limits.
        GainError: An unstable observer or plant step.
    """
    found = [check_start(sim.plant, sim.controller, q0, q0_given) if start is None else start]
    true = sim.plant.terms(q0, v0)
    nominal = true if sim.nominal is None else sim.nominal.terms(q0, v0)
    M0 = np.stack([np.asarray(sim.estimate.inertia(q, M), dtype=float)
                   for q, M in zip(q0, np.asarray(nominal.M), strict=True)])  # M̂ (B, n, n)
    found += observer_findings(sim, M0)
    step = _worst_step(sim, true, M0)
    if step is not None:
        found.append(_raise(step, GainError))
    found.append(reference_finding(sim, q0))
    return PreflightReport(tuple(found))
