"""The identification pipeline: base parameters → excitation → data → estimation → model."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from identification.base import BaseParameters, base_parameters
from identification.config import IdentificationConfig
from identification.consistency import ConsistencyReport, check_consistency, check_parameters
from identification.consistent import ConsistentEstimate, consistent_least_squares
from identification.data import JointData, condition, from_log, simulate_data
from identification.estimation import Conditioning, Estimate, least_squares, prepare, row_weights
from identification.excitation import ExcitationDesign, ExcitationProblem, design_excitation
from identification.model_file import identified_document, write_identified
from identification.regressor import FrictionTerms, Regressor
from identification.stribeck import StribeckFit, fit_stribeck
from phantom_ctrl.errors import ConfigError
from phantom_ctrl.model.friction import StribeckFriction
from phantom_ctrl.model.identified import with_parameters
from phantom_ctrl.model.loading import load_configured, load_robot
from phantom_ctrl.model.robot import RobotModel

__all__ = ["IdentificationResult", "run_identification", "format_table"]


@dataclass(frozen=True)
class IdentificationResult:
    """Everything one identification run produced.

    Attributes:
        regressor: The regressor.
        base: The base-parameter definition.
        estimate: The least-squares estimate.
        robot: The identified RobotModel: the physically consistent standard parameters of
            the SDP, or the minimal-norm ones when the config skips it.
        consistency: Consistency checks of the identified model (numpy, independent of the
            SDP).
        document: The identified-model file contents.
        design: The excitation design, if one was made.
        true_beta: β of the data-generating model, when known (else None).
        stribeck: The Stribeck fit of the friction residual, if requested.
        consistent: The SDP's physically consistent standard parameters, if configured.
        minimal_norm_consistent: Whether the minimal-norm standard parameters
            π_ref + K_b⁺(β̂ − K_b π_ref) pass the same check.
    """

    regressor: Regressor
    base: BaseParameters
    estimate: Estimate
    robot: RobotModel
    consistency: ConsistencyReport
    document: dict
    design: ExcitationDesign | None = None
    true_beta: np.ndarray | None = None
    stribeck: StribeckFit | None = None
    consistent: ConsistentEstimate | None = None
    minimal_norm_consistent: bool | None = None


def _regressor(cfg: IdentificationConfig, robot: RobotModel) -> Regressor:
    r = cfg.regressor
    terms = FrictionTerms(r.viscous, r.coulomb, r.offset, r.smooth_velocity)
    return Regressor(robot, terms, inertial=r.inertial, armature=r.armature)


def _design(cfg: IdentificationConfig, reg: Regressor, base: BaseParameters):
    e = cfg.excitation
    if e is None:
        return None
    problem = ExcitationProblem(
        reg,
        base,
        np.asarray(e.v_max, float),
        np.asarray(e.a_max, float),
        e.n_harmonics,
        e.base_frequency,
        e.margin,
        None if e.q_center is None else np.asarray(e.q_center),
        e.n_samples,
        e.criterion,
    )
    return design_excitation(problem, e.n_random, e.n_restarts, e.maxiter, e.seed)


def _true_friction(cfg: IdentificationConfig, n: int) -> StribeckFriction | None:
    f = getattr(cfg.data, "friction", None)  # simulated data only
    if f is None:
        return None
    if len(f.Fc) != n or len(f.Fv) != n:
        raise ConfigError(f"data.friction: Fc and Fv need {n} values each")
    return StribeckFriction(
        Fc=f.Fc, Fs=f.Fc, Fv=f.Fv, vs=np.ones(n), smooth_velocity=f.smooth_velocity
    )


def _data(
    cfg: IdentificationConfig, robot: RobotModel, design
) -> tuple[JointData, StribeckFriction | None]:
    """The data and the true friction coefficients by regressor kind (if known)."""
    d = cfg.data
    if d.source == "log":
        return from_log(d.path, d.run, d.torque, d.use_velocity), None
    if design is None:
        raise ConfigError("data.source 'simulate' needs an excitation section")
    t = np.arange(0.0, d.duration, 1.0 / d.rate)
    ref = design.trajectory.sample(t)
    friction = _true_friction(cfg, robot.nv)
    data = simulate_data(
        robot,
        ref.pos[:, 0],
        ref.vel[:, 0],
        ref.acc[:, 0],
        t,
        None if friction is None else friction.torque,
        d.noise_q,
        d.noise_tau,
        d.seed,
    )
    return data, friction


def _true_beta(reg: Regressor, base: BaseParameters, friction) -> np.ndarray:
    pi = np.array(reg.reference)
    values = {
        "viscous": None if friction is None else friction.Fv,
        "coulomb": None if friction is None else friction.Fc,
    }
    for k, name in enumerate(reg.names):
        kind, _, coord = name.rpartition(".")
        known = values.get(kind)
        if known is not None:
            pi[k] = known[reg.robot.actuated_names.index(coord)]
    return base.from_standard(pi)


def _stribeck(reg: Regressor, base: BaseParameters, est: Estimate, data: JointData) -> StribeckFit:
    """Fit Stribeck friction to τ minus the identified rigid-body (non-friction) part."""
    assert data.v is not None and data.a is not None  # conditioned data
    W_b = base.project(reg.matrix(data.q, data.v, data.a))
    rigid = np.array(
        [
            not n.startswith(("viscous.", "coulomb.", "offset."))
            for n in np.asarray(reg.names)[base.independent]
        ]
    )
    tau_rb = W_b[:, :, rigid] @ est.beta[rigid]
    return fit_stribeck(data.v, data.tau - reg.known_torque(data.q, data.v, data.a) - tau_rb)


def run_identification(cfg: IdentificationConfig) -> IdentificationResult:
    """Run the whole pipeline a config describes (nothing is written)."""
    robot = load_robot(cfg.robot) if isinstance(cfg.robot, str) else load_configured(cfg.robot)
    reg = _regressor(cfg, robot)
    base = base_parameters(reg, cfg.base.n_samples, cfg.base.seed, cfg.base.tol)
    design = _design(cfg, reg, base)
    raw, friction = _data(cfg, robot, design)
    e = cfg.estimation
    state_cutoff = e.cutoff if e.state_cutoff is None else e.state_cutoff
    data = condition(raw, state_cutoff, e.order, e.differentiation)
    W_b, tau = prepare(
        reg, base, data, Conditioning(e.cutoff, e.order, e.trim, e.decimate, e.velocity_threshold)
    )
    est = least_squares(W_b, tau, e.method)
    fit = _stribeck(reg, base, est, data) if e.stribeck else None
    ref = np.asarray(reg.reference)
    pi_min = ref + np.linalg.pinv(base.K_b) @ (est.beta - base.K_b @ ref)
    min_ok = all(b.consistent for b in check_parameters(robot, reg.names, pi_min))
    sdp, pi_hat = None, pi_min
    if cfg.consistent is not None:
        c = cfg.consistent
        weights = row_weights(W_b, tau, e.method)
        sdp = consistent_least_squares(
            reg, base, W_b, tau, weights, c.margin, c.prior_weight, c.solver
        )
        pi_hat = np.asarray(sdp.parameters)
    ident = with_parameters(robot, reg.names, pi_hat, name=f"{robot.name} (identified)")
    cons = check_consistency(ident, e.consistency_configs)
    extra = {
        "n_base": base.count,
        "n_base_inertial": base.n_inertial,
        "min_mass_eigenvalue": cons.min_mass_eigenvalue,
        "physically_consistent": cons.physically_consistent,
        "minimal_norm_physically_consistent": min_ok,
    }
    if design is not None:
        extra["excitation_condition_number"] = design.condition_number
        extra["random_median_condition_number"] = design.random_median
    doc = identified_document(reg, base, est, fit, extra, sdp)
    true_beta = _true_beta(reg, base, friction) if cfg.data.source == "simulate" else None
    return IdentificationResult(
        reg, base, est, ident, cons, doc, design, true_beta, fit, sdp, min_ok
    )


def format_table(result: IdentificationResult) -> str:
    """A text table: base parameter, unit, true, identified, error %."""
    base, est, true = result.base, result.estimate, result.true_beta
    lines = [f"{'#':>3}  {'unit':<10} {'true':>12} {'identified':>12} {'error %':>9}  combination"]
    for j, (name, unit) in enumerate(zip(base.names, base.units, strict=True)):
        b = est.beta[j]
        if true is None:
            t, err = "—", "—"
        else:
            t = f"{true[j]:.5e}"
            err = f"{100 * abs(b - true[j]) / abs(true[j]):.4f}" if true[j] != 0 else "—"
        lines.append(f"{j:>3}  {unit:<10} {t:>12} {b:>12.5e} {err:>9}  {name}")
    lines.append(
        f"base parameters: {base.count} ({base.n_inertial} inertial); "
        f"cond(W_b, column-normalised) = {est.condition_number:.3g}"
    )
    if result.design is not None:
        lines.append(
            f"excitation: optimised cond = {result.design.condition_number:.3g}, "
            f"median random = {result.design.random_median:.3g}"
        )
    if result.consistent is not None:
        lines.append(_consistent_line(result))
    c = result.consistency
    lines.append(
        f"min eig M(θ) = {c.min_mass_eigenvalue:.3e} kg·m²; "
        f"standard parameters physically consistent: {c.physically_consistent}"
    )
    return "\n".join(lines)


def _max_rel(a: np.ndarray, b: np.ndarray) -> float:
    nz = b != 0
    return float(np.max(np.abs(a[nz] - b[nz]) / np.abs(b[nz]))) if np.any(nz) else 0.0


def _consistent_line(result: IdentificationResult) -> str:
    sdp = result.consistent
    assert sdp is not None
    vs_true = (
        ""
        if result.true_beta is None
        else f", vs true {100 * _max_rel(np.asarray(sdp.beta), result.true_beta):.4f} %"
    )
    return (
        f"consistent standard parameters: SDP ({sdp.solver}, ε = {sdp.margin:g}, "
        f"λ = {sdp.prior_weight:g}), solve time {sdp.solve_time:.3f} s; "
        f"minimal-norm π consistent: {result.minimal_norm_consistent}\n"
        f"SDP base projection K_b π: max error vs identified "
        f"{100 * _max_rel(np.asarray(sdp.beta), result.estimate.beta):.4f} %{vs_true}; "
        f"weighted RMS residual {sdp.residual_ratio:.6f}× least squares"
    )


def write_result(result: IdentificationResult, out_dir: str | Path, filename: str) -> Path:
    """Write the identified-model file into ``out_dir`` (created if needed)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return write_identified(out / filename, result.document)
