"""Identifying the estimate model from the training part of recorded logs.

The physics-first stage of ``python -m phantom_ctrl.learn`` (docs/learn_from_logs.md): the
robot's joint-torque regressor (Pinocchio's, projected on the actuated joints, inertial base
parameters by QR) plus per-joint friction columns (viscous, Coulomb with a smooth sign,
offset), fitted to the logged torques on every segment of the training data:

1. the logged velocities (or the resampled angles) are low-pass filtered with a zero-phase
   Butterworth filter and differentiated into accelerations (central differences): offline,
   so no lag;
2. τ and every regressor column are filtered with the same filter (parallel filtering), the
   segment's ends trimmed, the rows decimated;
3. weighted least squares for the base parameters, then the physically consistent standard
   parameters nearest to them (an SDP on every body's pseudo-inertia) — or, with
   ``consistent: false``, the minimal-norm correction of the URDF's values.

The result is an identified-model file (:mod:`phantom_ctrl.model.identified`) that
``estimate: {identified: FILE, friction: true}`` loads, in ``learn`` and in ``sim``. This is
the one place where ``phantom_ctrl`` uses the ``identification`` package.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from phantom_ctrl.learn.config import IdentifyCfg
from phantom_ctrl.model.robot import RobotModel

__all__ = ["Identification", "identify_from_segments"]


@dataclass(frozen=True)
class Identification:
    """What :func:`identify_from_segments` produced.

    Attributes:
        document: The identified-model file's contents (write with
            ``identification.model_file.write_identified``).
        condition_number: Of the stacked base regressor with unit-norm columns.
        n_rows: Regression rows used (samples × joints).
        n_base: Number of base parameters (inertial and friction).
        residual_rms_Nm: Per joint RMS of the filtered torque minus the identified model's
            [N·m], on the regression rows.
        physically_consistent: Whether every body of the identified model is consistent.
        warnings: One line each (a poorly exciting log).
    """

    document: dict[str, Any]
    condition_number: float
    n_rows: int
    n_base: int
    residual_rms_Nm: list[float]
    physically_consistent: bool
    warnings: tuple[str, ...]


def identify_from_segments(
    robot: RobotModel,
    segments: Sequence[tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray]],
    cfg: IdentifyCfg,
) -> Identification:
    """Identify base parameters and friction from gap-free segments on a uniform period.

    Args:
        robot: The robot the logs come from (its URDF values are the prior and reference).
        segments: Per segment (t (K,) [s], q (K, n) [rad], v (K, n) [rad/s] or None, τ (K, n)
            [N·m]), τ simultaneous with the state.
        cfg: The ``identify`` section.

    Raises:
        ConfigError: Too few samples, or cvxpy missing for the SDP.
        ModelError: If the solver fails.
    """
    from identification.consistency import check_consistency, check_parameters
    from identification.consistent import consistent_least_squares
    from identification.estimation import row_weights
    from identification.model_file import identified_document
    from phantom_ctrl.model.identified import with_parameters

    eps_grid = (cfg.smooth_velocity if isinstance(cfg.smooth_velocity, list)
                else [cfg.smooth_velocity])
    best = None
    for eps in eps_grid:
        fit = _least_squares(robot, segments, cfg, eps)
        if best is None or fit[-1] < best[-1]:
            best = fit
    assert best is not None
    reg, base, W_b, tau, est, _ = best
    ref = np.asarray(reg.reference)
    pi_hat = ref + np.linalg.pinv(base.K_b) @ (est.beta - base.K_b @ ref)
    sdp = None
    if cfg.consistent:
        sdp = consistent_least_squares(reg, base, W_b, tau, row_weights(W_b, tau, cfg.method),
                                       cfg.margin, cfg.prior_weight)
        pi_hat = np.asarray(sdp.parameters)
    ident = with_parameters(robot, reg.names, pi_hat, name=f"{robot.name} (identified)")
    consistent = check_consistency(ident, 50).physically_consistent
    bodies_ok = all(b.consistent for b in check_parameters(robot, reg.names, pi_hat))
    residual = tau - W_b @ (base.K_b @ pi_hat)
    warnings = []
    if est.condition_number > cfg.warn_condition:
        warnings.append(f"identify: the regressor's condition number {est.condition_number:.3g} "
                        f"is above {cfg.warn_condition:g}: the logs excite the parameters "
                        "poorly (wider, faster motion of every joint helps); the prior keeps "
                        "the unexcited ones near the URDF's values")
    extra = {"n_base": base.count, "n_base_inertial": base.n_inertial,
             "physically_consistent": bool(consistent and bodies_ok),
             "source": "phantom_ctrl.learn (training part of the logs)"}
    if len(eps_grid) > 1:
        extra["smooth_velocity_candidates"] = [e for e in eps_grid if e is not None]
    doc = identified_document(reg, base, est, None, extra, sdp)
    return Identification(doc, float(est.condition_number), int(tau.size), int(base.count),
                          np.sqrt(np.mean(residual**2, axis=0)).tolist(),
                          bool(consistent and bodies_ok), tuple(warnings))


def _least_squares(robot: RobotModel, segments: Sequence, cfg: IdentifyCfg,
                   eps: float | None) -> tuple:
    """(regressor, base, W_b, τ, estimate, weighted residual) with the smooth sign's ε."""
    from identification.base import base_parameters
    from identification.data import JointData, condition
    from identification.estimation import Conditioning, least_squares, prepare, row_weights
    from identification.regressor import FrictionTerms, Regressor
    from phantom_ctrl.errors import ConfigError

    terms = FrictionTerms(cfg.viscous, cfg.coulomb, cfg.offset, eps)
    reg = Regressor(robot, terms, inertial="nonzero", armature="identify")
    base = base_parameters(reg, 300, 0, 1e-8)
    conditioning = Conditioning(cfg.cutoff, cfg.order, cfg.trim_s, cfg.decimate)
    W_parts, tau_parts = [], []
    for t, q, v, tau in segments:
        if t.size < 3 or t[-1] - t[0] <= 2 * cfg.trim_s:
            continue
        data = condition(JointData(t, q, tau, v), cfg.cutoff, cfg.order, "central")
        try:
            W_b, tau_f = prepare(reg, base, data, conditioning)
        except ConfigError:
            continue  # a segment too short after trimming: the others may do
        W_parts.append(W_b)
        tau_parts.append(tau_f)
    if not W_parts or sum(w.shape[0] for w in W_parts) * robot.nv < 2 * base.count:
        raise ConfigError(f"identify: too little training data for {base.count} base "
                          f"parameters (segments shorter than 2·trim_s = {2 * cfg.trim_s} s "
                          "are not used)")
    W_b, tau = np.concatenate(W_parts), np.concatenate(tau_parts)
    est = least_squares(W_b, tau, cfg.method)
    w = row_weights(W_b, tau, "ols")  # one pooled weight: residuals comparable across ε
    res = float(np.sum(((tau - W_b @ est.beta) * w) ** 2))
    return reg, base, W_b, tau, est, res
