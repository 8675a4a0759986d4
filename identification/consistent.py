"""Physically consistent standard parameters by semidefinite programming.

The LMI formulation of Wensing, Kim and Slotine (2017), "Linear matrix inequalities for
physically consistent inertial parameter identification": every body's pseudo-inertia J(π)
(:func:`identification.consistency.pseudo_inertia`, linear in π) must be positive definite.
With the rows weighted as in the base-parameter fit (Gautier's 1/σ̂_i), the problem is

    min_π ‖W̄ π − τ̄‖² + λ Σ_k ((π_k − π_ref,k)/s_k)²
    s.t.  T_b J_b(π) T_b ⪰ ε·1₄ per body,  armature ≥ 0,  viscous ≥ 0,  Coulomb ≥ 0.

W̄ π = W̄_b K_b π, so only the b base combinations are fitted; the data term is the weighted
base-parameter residual ‖R (K_b π − β̂_LS)‖² (plus a constant), R from a QR of the weighted base
regressor, which keeps the conic problem at b rows however long the data. The λ term is a weak
prior towards the URDF/CAD values; it selects the standard parameters along the directions the
data cannot see. s_k and T_b scale each body by its nominal mass m₀ and length
L = √(tr Σ₀ / m₀) (the body's RMS radius about its joint): s = m₀, m₀L, m₀L² for m, h, I, and
T_b = diag(1/L, 1/L, 1/L, 1)/√m₀, so the margin ε and λ are dimensionless (λ = 1 is a Gaussian
prior with one body scale of standard deviation). Bodies are the Pinocchio tree bodies whose
parameters the regressor carries: for a coupled device (q_tree = Gθ) the regressor is
Gᵀ Y_tree, linear in the tree bodies' parameters, so the LMIs are those of the tree bodies.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Literal

import numpy as np

from identification.base import BaseParameters
from identification.consistency import BodyCheck, check_parameters, pseudo_inertia
from identification.data import JointData
from identification.estimation import Conditioning, prepare, row_weights
from identification.regressor import Regressor
from phantom_ctrl.errors import ConfigError, ModelError, ShapeError
from phantom_ctrl.model.coupling import movable_joint_names
from phantom_ctrl.model.identified import INERTIAL_FIELDS
from phantom_ctrl.model.terms import readonly

__all__ = ["ConsistentEstimate", "consistent_least_squares", "identify_consistent"]

Solver = Literal["CLARABEL", "SCS"]
_SOLVERS = ("CLARABEL", "SCS")
_MAX_CURVATURE = 1e12  # largest curvature of the data term relative to the prior's (see below)
_OPTIONS = {"CLARABEL": {}, "SCS": {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iters": 200_000}}
_FRICTION = ("viscous.", "coulomb.", "offset.")  # no prior (the URDF has no friction)
_NONNEGATIVE = ("armature.", "viscous.", "coulomb.")


@dataclass(frozen=True)
class ConsistentEstimate:
    """Physically consistent standard parameters fitted to the data.

    Attributes:
        parameters: π̂ in the regressor's parameter order, shape (p,) (SI units).
        beta: Their base-parameter projection K_b π̂, shape (b,).
        beta_ls: The unconstrained weighted least-squares β̂ of the same rows, shape (b,).
        weights: Row weight of each joint 1/σ̂_i, shape (n,) [1/(N·m)].
        excess_chi2: ‖W̄_b (K_b π̂ − β̂_LS)‖², the increase of the weighted residual sum of
            squares over least squares, in noise units [-].
        rss_ls: Weighted residual sum of squares of β̂_LS [-].
        bodies: The independent numpy check of every body of π̂ (see
            :func:`identification.consistency.check_parameters`).
        constrained: Tree joints whose body carries the LMI.
        margin: ε of T J T ⪰ ε·1₄ [-].
        prior_weight: λ [-].
        solver: Conic solver used.
        status: Solver status reported by cvxpy.
        solve_time: Wall time of building and solving the SDP with cvxpy [s] (informational;
            the import of cvxpy is not counted).
    """

    parameters: np.ndarray
    beta: np.ndarray
    beta_ls: np.ndarray
    weights: np.ndarray
    excess_chi2: float
    rss_ls: float
    bodies: tuple[BodyCheck, ...]
    constrained: tuple[str, ...]
    margin: float
    prior_weight: float
    solver: str
    status: str
    solve_time: float

    @property
    def physically_consistent(self) -> bool:
        """Every body passes the numpy check (J ≻ 0, m > 0, strict triangle inequality)."""
        return all(b.consistent for b in self.bodies)

    @property
    def residual_ratio(self) -> float:
        """RMS weighted residual of π̂ over that of unconstrained least squares (≥ 1)."""
        return float(np.sqrt((self.rss_ls + self.excess_chi2) / self.rss_ls))


@dataclass(frozen=True)
class _Body:
    joint: str
    cols: np.ndarray  # indices into π
    fields: np.ndarray  # their index in INERTIAL_FIELDS
    fixed: np.ndarray  # (10,) nominal values of the fields not in π
    mass: float  # nominal m₀ [kg]
    length: float  # nominal L [m]

    def field_scale(self) -> np.ndarray:
        """Scale of the 10 fields: m₀, m₀L (h), m₀L² (I)."""
        m, L = self.mass, self.length
        return np.array([m] + [m * L] * 3 + [m * L * L] * 6)

    def transform(self) -> np.ndarray:
        """T = diag(1/L, 1/L, 1/L, 1)/√m₀."""
        return np.diag([1 / self.length] * 3 + [1.0]) / np.sqrt(self.mass)


def _bodies(regressor: Regressor) -> list[_Body]:
    """The tree bodies whose mass is one of the regressor's parameters."""
    model, names = regressor.robot.pin_model, list(regressor.names)
    out = []
    for joint in movable_joint_names(model):
        if f"{joint}.m" not in names:
            continue  # mass fixed by the model: J is not a free parameter
        nominal = np.array(model.inertias[model.getJointId(joint)].toDynamicParameters())
        fields = [f for f, fld in enumerate(INERTIAL_FIELDS) if f"{joint}.{fld}" in names]
        cols = [names.index(f"{joint}.{INERTIAL_FIELDS[f]}") for f in fields]
        fixed = nominal.copy()
        fixed[fields] = 0.0
        m0 = float(nominal[0])
        if not m0 > 0:
            raise ModelError(f"body of joint {joint!r} has a non-positive nominal mass {m0:g} kg")
        trace = float(np.trace(pseudo_inertia(nominal)[:3, :3]))
        length = float(np.sqrt(trace / m0)) if trace > 0 else 1.0
        out.append(_Body(joint, np.array(cols), np.array(fields), fixed, m0, length))
    return out


def _scales(regressor: Regressor, bodies: list[_Body], RK: np.ndarray) -> np.ndarray:
    """Per-parameter scale s_k (the prior's standard deviation for the non-friction ones).

    Friction has no prior; its scale only balances the columns of the data term: each friction
    column of R K_b S gets the median norm of the others, whatever the noise level.
    """
    ref = np.asarray(regressor.reference)
    s = np.where(ref != 0.0, np.abs(ref), 1.0)
    for body in bodies:
        s[body.cols] = body.field_scale()[body.fields]
    friction = np.array([n.startswith(_FRICTION) for n in regressor.names])
    norms = np.linalg.norm(RK * s, axis=0)
    others = norms[~friction & (norms > 0)]
    typical = float(np.median(others)) if others.size else 1.0
    for k in np.flatnonzero(friction):
        norm = float(np.linalg.norm(RK[:, k]))
        s[k] = typical / norm if norm > 0 else 1.0
    return s


def _lmi(body: _Body, ref: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """T J T = C + reshape(M x) for π = π_ref + s ⊙ x; returns C (4, 4) and M (16, p)."""
    T = body.transform()
    pi0 = body.fixed.copy()
    pi0[body.fields] = ref[body.cols]
    C = T @ pseudo_inertia(pi0) @ T
    M = np.zeros((16, ref.size))
    for col, f in zip(body.cols, body.fields, strict=True):
        unit = np.zeros(10)
        unit[f] = s[col]
        M[:, col] = (T @ pseudo_inertia(unit) @ T).reshape(-1, order="F")
    return C, M


def _check_inputs(W_b, tau, weights, margin, prior_weight, solver) -> None:
    if W_b.ndim != 3 or tau.shape != W_b.shape[:2]:
        raise ShapeError(f"W_b (K, n, b) and tau (K, n) mismatch: {W_b.shape}, {tau.shape}")
    if weights.shape != (W_b.shape[1],) or not np.all(np.isfinite(weights) & (weights > 0)):
        raise ShapeError(f"weights must be {W_b.shape[1]} positive finite values")
    if not 0 < margin < 0.5:
        raise ConfigError(f"consistent.margin must be in (0, 0.5), got {margin!r}")
    if not (np.isfinite(prior_weight) and prior_weight >= 0):
        raise ConfigError(f"consistent.prior_weight must be >= 0, got {prior_weight!r}")
    if solver not in _SOLVERS:
        raise ConfigError(f"consistent.solver must be one of {_SOLVERS}, got {solver!r}")


def _cvxpy():
    try:
        import cvxpy as cp
    except ImportError:  # pragma: no cover - the identification extra is installed in CI
        raise ConfigError(
            "physically consistent identification needs cvxpy and clarabel: "
            "pip install 'phantom_ctrl[identification]' (or set consistent: null)"
        ) from None
    return cp


def _solve_sdp(cp, A, r, bodies, ref, s, regressor, margin, prior_weight, solver):
    """Solve for x (π = π_ref + s ⊙ x) with the cvxpy module ``cp``; returns (x, status)."""
    p = ref.size
    x = cp.Variable(p)
    prior = [k for k, n in enumerate(regressor.names) if not n.startswith(_FRICTION)]
    # Noise-free data give weights 1/σ̂ so large that the data term's curvature dwarfs the
    # prior's and the LMIs' (an interior-point solver then reports a false infeasibility):
    # scale it down to at most _MAX_CURVATURE (an effective noise floor; noisy data stay far
    # below it: the shipped PHANToM run has 2e9).
    curvature = float(np.linalg.norm(A, 2)) ** 2
    root_c = np.sqrt(min(1.0, _MAX_CURVATURE / curvature)) if curvature > 0 else 1.0
    data_term = cp.sum_squares((root_c * A) @ x - root_c * r)
    cost = data_term + prior_weight * cp.sum_squares(x[prior])
    cons = []
    for body in bodies:
        C, M = _lmi(body, ref, s)
        J = C + cp.reshape(M @ x, (4, 4), order="F")
        cons.append(0.5 * (J + J.T) >> margin * np.eye(4))
    sign = [k for k, n in enumerate(regressor.names) if n.startswith(_NONNEGATIVE)]
    if sign:
        cons.append(x[sign] >= -ref[sign] / s[sign])
    problem = cp.Problem(cp.Minimize(cost), cons)
    try:
        problem.solve(solver=solver, **_OPTIONS[solver])
    except cp.error.SolverError as exc:
        raise ModelError(f"consistent identification: solver {solver} failed ({exc})") from None
    if x.value is None or problem.status not in ("optimal", "optimal_inaccurate"):
        raise ModelError(f"consistent identification: solver {solver} returned {problem.status}")
    return np.asarray(x.value, dtype=float), str(problem.status)


def consistent_least_squares(
    regressor: Regressor,
    base: BaseParameters,
    W_b: np.ndarray,
    tau: np.ndarray,
    weights: np.ndarray | None = None,
    margin: float = 1e-6,
    prior_weight: float = 1.0,
    solver: Solver = "CLARABEL",
) -> ConsistentEstimate:
    """Physically consistent standard parameters fitting τ_k ≈ W_{b,k} K_b π (an SDP).

    Args:
        regressor: The regressor (parameter names, nominal values π_ref, the robot's bodies).
        base: Its base-parameter definition (K_b).
        W_b: Base regressor per sample, shape (K, n, b), as fitted by
            :func:`identification.estimation.least_squares` (see
            :func:`identification.estimation.prepare`).
        tau: Torques, shape (K, n) [N·m] (known armature torque already subtracted).
        weights: Row weight of each joint [1/(N·m)]; default Gautier's WLS weights
            (:func:`identification.estimation.row_weights`).
        margin: ε of T_b J_b T_b ⪰ ε·1₄ (dimensionless, relative to the nominal body).
        prior_weight: λ of the prior towards π_ref (0: none; the solution is then any
            minimiser along the unidentifiable directions).
        solver: ``"CLARABEL"`` or ``"SCS"``.

    Returns:
        The estimate, with the independent numpy check of every body.

    Raises:
        ShapeError: On inconsistent shapes or bad weights.
        ConfigError: On a bad margin, prior weight or solver, or cvxpy missing.
        ModelError: If the solver fails or a body has no positive nominal mass.
    """
    W_b, tau = np.asarray(W_b, dtype=float), np.asarray(tau, dtype=float)
    w = row_weights(W_b, tau, "wls") if weights is None else np.asarray(weights, dtype=float)
    _check_inputs(W_b, tau, w, margin, prior_weight, solver)
    b = W_b.shape[2]
    A_w, y = (W_b * w[None, :, None]).reshape(-1, b), (tau * w).reshape(-1)
    Q, R = np.linalg.qr(A_w)
    beta_ls = np.linalg.lstsq(R, Q.T @ y, rcond=None)[0]
    rss_ls = float(np.sum((y - A_w @ beta_ls) ** 2))
    ref, bodies = np.asarray(regressor.reference, dtype=float), _bodies(regressor)
    s = _scales(regressor, bodies, R @ base.K_b)
    cp = _cvxpy()  # imported outside the timed solve
    start = time.perf_counter()
    x, status = _solve_sdp(
        cp, (R @ base.K_b) * s, R @ (beta_ls - base.K_b @ ref), bodies, ref, s, regressor,
        margin, prior_weight, solver,
    )  # fmt: skip
    solve_time = time.perf_counter() - start
    pi = ref + s * x
    beta = base.K_b @ pi
    return ConsistentEstimate(
        parameters=readonly(pi),
        beta=readonly(beta),
        beta_ls=readonly(beta_ls),
        weights=readonly(w),
        excess_chi2=float(np.sum((R @ (beta - beta_ls)) ** 2)),
        rss_ls=rss_ls,
        bodies=check_parameters(regressor.robot, regressor.names, pi),
        constrained=tuple(body.joint for body in bodies),
        margin=float(margin),
        prior_weight=float(prior_weight),
        solver=solver,
        status=status,
        solve_time=solve_time,
    )


def identify_consistent(
    regressor: Regressor,
    base: BaseParameters,
    data: JointData,
    method: Literal["ols", "wls"] = "wls",
    conditioning: Conditioning | None = None,
    margin: float = 1e-6,
    prior_weight: float = 1.0,
    solver: Solver = "CLARABEL",
) -> ConsistentEstimate:
    """Physically consistent standard parameters from complete joint data.

    Takes the same data as :func:`identification.estimation.identify` (θ, θ̇, θ̈ measured or
    from :func:`identification.data.condition`, τ), simulated or read from a log
    (:func:`identification.data.from_log`), builds the same conditioned rows and weights them
    the same way (``method``), then solves the SDP of :func:`consistent_least_squares`.

    Args:
        regressor: The regressor.
        base: The base-parameter definition.
        data: Complete data (q [rad], v [rad/s], a [rad/s²], tau [N·m]).
        method: Row weighting: ``"wls"`` (per joint 1/σ̂_i) or ``"ols"`` (one pooled 1/σ̂).
        conditioning: Parallel filtering, trimming, decimation; default none.
        margin: ε of the pseudo-inertia LMI (dimensionless).
        prior_weight: λ of the prior towards the nominal parameters.
        solver: ``"CLARABEL"`` or ``"SCS"``.

    Raises:
        ConfigError: On incomplete data, too few samples, bad settings or cvxpy missing.
        ModelError: If the solver fails.
    """
    W_b, tau = prepare(regressor, base, data, conditioning)
    if method not in ("ols", "wls"):
        raise ConfigError(f"estimation method must be 'ols' or 'wls', got {method!r}")
    weights = row_weights(W_b, tau, method)
    return consistent_least_squares(
        regressor, base, W_b, tau, weights, margin, prior_weight, solver
    )
