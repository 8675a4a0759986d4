"""Null-space posture damping (and optional stiffness) for redundant arms.

A position task (3 rows of J) leaves n − 3 joint directions free on a 6- or 7-DOF arm: the
end-effector orientation and, for the Panda, the elbow. The impedance law of Eq. (3) does not
act on them, so they drift. This term adds a joint-space posture torque projected so that it
produces no task-space effect::

    τ_null = N τ₀,   τ₀ = K_null (q_home − q) − D_null q̇,   N = I − Jᵀ J̄ᵀ

with one of two generalised inverses of the 3 × n position Jacobian J:

* ``"dynamic"`` (default, Khatib's dynamically consistent inverse on the estimate model):
  J̄ = M̂⁻¹ Jᵀ Λ, Λ = (J M̂⁻¹ Jᵀ + μ I)⁻¹. Then J M̂⁻¹ τ_null = 0 (for μ = 0): the null-space
  torque causes no end-effector *acceleration*, so the task impedance is exactly Eq. (3)'s.
* ``"simple"``: J̄ = Jᵀ (J Jᵀ + λ² I)⁻¹, N symmetric. Then J τ_null = 0 (for λ = 0): the
  static task force (J Jᵀ)⁻¹ J τ_null it maps to is zero, but it can accelerate the end
  effector through the off-diagonal inertia.

Near a singularity Λ (or (JJᵀ)⁻¹) blows up; ``singular_damping`` λ [m] regularises it (for the
dynamic inverse μ = λ² · tr(M̂⁻¹)/n [1/kg], the same relative damping). For a square J the
projector is zero and the term vanishes.
"""

from __future__ import annotations

from collections import namedtuple
from typing import Any, Literal

import numpy as np

from phantom_ctrl.components import Gain, Strict
from phantom_ctrl.controllers.jacobian import DEFAULT_SINGULAR_DAMPING
from phantom_ctrl.controllers.scaled_gains import (
    StartInertia,
    null_space_damping,
    null_space_gains,
)
from phantom_ctrl.errors import GainError, ShapeError
from phantom_ctrl.jit import njit
from phantom_ctrl.linalg import gram, matvec, solve, tmatvec
from phantom_ctrl.model.terms import DynamicsTerms, State

__all__ = ["NullSpaceCfg", "NullSpacePosture", "NullSpaceModel", "NullSpaceData", "null_space_data",
           "null_space_torque", "null_space_step", "task_mobility",
           "joint_gains_with", "null_space_from"]


class NullSpaceCfg(Strict):
    """Null-space posture term of a redundant arm (impedance only, see NullSpacePosture).

    D_null [N·m·s/rad] and K_null [N·m/rad] per joint (or scalar); null: derived from
    diag M(q0) with the controller's natural frequency and damping ratio, the projector's
    inverse then regularised in the arm's inertia scale
    (:mod:`~phantom_ctrl.controllers.scaled_gains`; both null is the default on a robot other
    than the PHANToM). The posture target is the run's start pose (``robot.q0`` or the
    robot's home posture); projector ``dynamic`` (dynamically consistent, J M̂⁻¹ τ_null = 0)
    or ``simple`` (J τ_null = 0).
    """

    damping: Gain | None = 0.0
    stiffness: Gain | None = 0.0
    projector: Literal["dynamic", "simple"] = "dynamic"

PROJECTORS = ("dynamic", "simple")


def _joint_gain(value: float | np.ndarray, name: str) -> np.ndarray:
    a = np.array(value, dtype=float).reshape(-1)
    if a.size == 0 or not np.all(np.isfinite(a)) or np.any(a < 0):
        raise GainError(f"{name} must be a finite scalar or per-joint vector >= 0, got {value!r}")
    a.setflags(write=False)
    return a


#: The null-space term's parameters: posture stiffness K and damping D per joint (n,)
#: [N·m/rad, N·m·s/rad], the dynamically consistent projector (else the simple one) and λ [m]
#: of the projector's inverse.
NullSpaceModel = namedtuple("NullSpaceModel", "K D dynamic lam")
#: Its scratch: τ₀, M̂⁻¹τ₀ (n,), J M̂⁻¹ (3, n), the 3 × 3 system, its right-hand side and
#: solution f (3,), the 3 × 3 LU, and Jᵀ f (n,).
NullSpaceData = namedtuple("NullSpaceData", "tau0 x0 X A3 w3 f3 lu3 out")


def null_space_data(n: int) -> NullSpaceData:
    """The null-space term's scratch for n joints."""
    e = np.empty
    return NullSpaceData(e(n), e(n), e((3, n)), e((3, 3)), e(3), e(3), e((3, 7)), e(n))


@njit(cache=True, _nrt=False)
def null_space_step(ns, nd, J, A, q, v, home, tau):  # pragma: no cover - compiled
    """τ += τ_null of one run, τ_null = τ₀ − Jᵀ f, τ₀ = K (q_home − q) − D q̇ (module docstring).

    ``ns`` a :data:`NullSpaceModel` (None: a law without the term, nothing added; Numba then
    drops the code), ``nd`` its :data:`NullSpaceData`; J the task Jacobian (3, n); A = M̂⁻¹
    (n, n), used by the dynamic projector; q, v, home: the state and the posture target (n,);
    ``tau`` [N·m] the law's torque (n,). Called by the laws' steps and, for the check of the
    gains before the first period, from Python (one compiled version for both).
    """
    if ns is None:
        return
    n = q.shape[0]
    lam2 = ns.lam * ns.lam
    tau0, X, A3, w3, f3 = nd.tau0, nd.X, nd.A3, nd.w3, nd.f3
    for i in range(n):
        tau0[i] = ns.K[i] * (home[i] - q[i]) - ns.D[i] * v[i]
    if ns.dynamic:  # A = J M̂⁻¹ Jᵀ + μ I, w = J M̂⁻¹ τ₀, μ = λ² tr(M̂⁻¹)/n
        task_mobility(J, A, lam2, X, A3)
        matvec(A, tau0, nd.x0)
        matvec(J, nd.x0, w3)
    else:  # A = J Jᵀ + λ² I, w = J τ₀
        gram(J, J, lam2, A3)
        matvec(J, tau0, w3)
    solve(A3, w3, f3, nd.lu3)
    out = nd.out
    tmatvec(J, f3, out)
    for i in range(n):
        tau[i] += tau0[i] - out[i]


@njit(cache=True, _nrt=False, inline="always")  # (as linalg.gram: called where it is used)
def task_mobility(J, A, lam2, X, out):  # pragma: no cover - compiled
    """J M̂⁻¹ Jᵀ + μ I into ``out`` (3, 3), μ = λ² tr(M̂⁻¹)/n; X = J M̂⁻¹ (3, n) on the way.

    The inverse of the task inertia Λ = (J M̂⁻¹ Jᵀ)⁻¹ [kg], damped near singularities with
    μ = ``lam2`` tr(M̂⁻¹)/n (λ² [m²] in the scale of the mean joint mobility); A = M̂⁻¹.
    """
    n = A.shape[0]
    tr = 0.0
    for i in range(n):
        tr += A[i, i]
    for c in range(3):  # X = J M̂⁻¹ (M̂ symmetric)
        for i in range(n):
            s = 0.0
            for m in range(n):
                s += J[c, m] * A[m, i]
            X[c, i] = s
    gram(J, X, lam2 * tr / n, out)


@njit(cache=True)
def _torque_batch(ns, nd, J, A, Q, V, HOME):  # pragma: no cover - compiled
    B, n = Q.shape
    out = np.zeros((B, n))
    for b in range(B):
        null_space_step(ns, nd, J[b], A[b], Q[b], V[b], HOME[b], out[b])
    return out


def null_space_torque(
    tau0: np.ndarray, J: np.ndarray, M: np.ndarray, projector: str = "dynamic",
    singular_damping: float = 0.0,
) -> np.ndarray:
    """Project joint torques τ₀ (B, n) [N·m] into the null space of the task Jacobian.

    The compiled :func:`null_space_step` with τ₀ as the posture torque (K = 1, D = 0 about
    q_home = τ₀, q = 0).

    Args:
        tau0: Joint torques to project, shape (B, n) [N·m].
        J: Task (position) Jacobians, shape (B, 3, n) [m/rad].
        M: Inertia matrices of the estimate model, shape (B, n, n) [kg·m²] (``"dynamic"``).
        projector: ``"dynamic"`` (J M⁻¹ N = 0) or ``"simple"`` (J^{T+} N = 0).
        singular_damping: λ [m] regularising the 3 × 3 inverse near singularities.

    Returns:
        τ_null = τ₀ − Jᵀ f, shape (B, n) [N·m], with f the task force that τ₀ would produce.
    """
    tau0 = np.ascontiguousarray(tau0, dtype=float)
    B, n = tau0.shape
    J = np.ascontiguousarray(np.broadcast_to(J, (B, 3, n)), dtype=float)
    A = np.ascontiguousarray(np.linalg.inv(M) if projector == "dynamic" else np.zeros((B, n, n)),
                             dtype=float)
    ns = NullSpaceModel(np.ones(n), np.zeros(n), projector == "dynamic", float(singular_damping))
    nd, zeros, out = null_space_data(n), np.zeros(n), np.zeros((B, n))
    for b in range(B):  # (the laws' own compiled step: no batch kernel compiled for a check)
        null_space_step(ns, nd, J[b], A[b], zeros, zeros, tau0[b], out[b])
    return out


class NullSpacePosture:
    """τ_null = N [K_null (q_home − q) − D_null q̇], projected as the module docstring says.

    Args:
        damping: D_null, scalar or per joint [N·m·s/rad], >= 0.
        stiffness: K_null, scalar or per joint [N·m/rad], >= 0 (0: damping only, the posture
            then drifts freely but every null-space motion decays).
        q_home: Posture the stiffness pulls toward (n,) [rad]; None takes each run's
            configuration at :meth:`reset`.
        projector: ``"dynamic"`` or ``"simple"``.
        singular_damping: λ [m] of the projector's inverse (see the module docstring).

    Raises:
        GainError: On negative or non-finite gains, an unknown projector or a negative λ.
    """

    def __init__(
        self,
        damping: float | np.ndarray = 0.0,
        stiffness: float | np.ndarray = 0.0,
        q_home: np.ndarray | None = None,
        projector: str = "dynamic",
        singular_damping: float = DEFAULT_SINGULAR_DAMPING,
    ):
        if projector not in PROJECTORS:
            raise GainError(f"projector must be one of {PROJECTORS}, got {projector!r}")
        if not (np.isfinite(singular_damping) and singular_damping >= 0):
            raise GainError(f"singular_damping must be >= 0 [m], got {singular_damping}")
        self.D = _joint_gain(damping, "null-space damping")
        self.K = _joint_gain(stiffness, "null-space stiffness")
        self.q_home = None if q_home is None else np.array(q_home, dtype=float).reshape(-1)
        if self.q_home is not None:
            self._check_sizes(self.q_home.size)
        self.projector = projector
        self.singular_damping = float(singular_damping)
        self._home: np.ndarray | None = None

    def reset(self, state0: State) -> None:
        """Fix the posture target: ``q_home`` or the initial configuration of every run."""
        q0 = np.atleast_2d(np.asarray(state0.q, dtype=float))
        n = q0.shape[-1]
        self._check_sizes(n)
        if self.q_home is None:
            self._home = q0.copy()
        elif self.q_home.shape != (n,):
            raise ShapeError(f"null-space q_home has shape {self.q_home.shape}, expected ({n},)")
        else:
            self._home = np.broadcast_to(self.q_home, q0.shape).copy()

    def _check_sizes(self, n: int) -> None:
        for name, gain in (("damping", self.D), ("stiffness", self.K)):
            if gain.size not in (1, n):
                raise ShapeError(f"null-space {name} has {gain.size} entries for {n} joints")

    def compiled(self, n: int) -> NullSpaceModel:
        """The term's parameters for n joints (part of its controller's compiled law)."""
        ones = np.ones(n)
        return NullSpaceModel(self.K * ones, self.D * ones, self.projector == "dynamic",
                              self.singular_damping)

    def home(self, state: State) -> np.ndarray:
        """The posture target of every run (B, n) [rad]: as :meth:`reset` fixed it."""
        return np.asarray(state.q, dtype=float) if self._home is None else self._home

    def torque(self, state: State, terms: DynamicsTerms) -> np.ndarray:
        """The projected posture torque (B, n) [N·m] on the estimate model's terms."""
        q = np.ascontiguousarray(state.q, dtype=float)
        B, n = q.shape
        A = np.linalg.inv(terms.M) if self.projector == "dynamic" else np.zeros((B, n, n))
        return _torque_batch(self.compiled(n), null_space_data(n),
                             np.ascontiguousarray(terms.J, dtype=float),
                             np.ascontiguousarray(A), q,
                             np.ascontiguousarray(state.v, dtype=float),
                             np.ascontiguousarray(self.home(state), dtype=float))


def joint_gains_with(ns: NullSpacePosture | None, Kq: np.ndarray, Dq: np.ndarray, J: np.ndarray,
                     M_hat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A law's joint gains (K_q, D_q) (n, n) plus its null-space term's N K_null, N D_null.

    At one posture: J (3, n) [m/rad], M̂ (n, n) [kg·m²] (the projector's); as given without a
    term (``ns`` None).
    """
    if ns is None:
        return Kq, Dq
    n = J.shape[1]
    N = null_space_torque(np.eye(n), np.broadcast_to(J, (n, 3, n)),
                          np.broadcast_to(M_hat, (n, n, n)), ns.projector,
                          ns.singular_damping).T
    return Kq + N * (ns.K * np.ones(n)), Dq + N * (ns.D * np.ones(n))


def null_space_from(section: Any, q_home: np.ndarray,
                    start: StartInertia | None) -> NullSpacePosture | None:
    """The null-space term of a controller section (its ``null_space``), or None.

    ``section`` has ``null_space`` (a :class:`NullSpaceCfg` or None), ``singular_damping``,
    ``natural_frequency`` and ``damping_ratio``. Null gains are derived from the robot at its
    start posture (``start``), the projector's λ then set in the arm's inertia scale; a
    3-joint arm (a square J) gets no term.

    Raises:
        GainError: Derived gains without the robot at hand, or invalid gains (named).
        ShapeError: Gains of the wrong length (named).
    """
    ns = section.null_space
    if ns is None:
        return None
    given = section.singular_damping
    lam = DEFAULT_SINGULAR_DAMPING if given is None else given
    K: Any = ns.stiffness
    D: Any = ns.damping
    if K is None or D is None:
        if q_home.size <= 3:
            return None  # no joint beyond the position task's three: no null space
        if start is None:
            raise GainError("controller.null_space: null gains are derived from the robot at "
                            "its start posture; build from a config or give them")
        K_d, D_d = null_space_gains(start, section.natural_frequency, section.damping_ratio)
        K, D = (K_d if K is None else K), (D_d if D is None else D)
        lam = null_space_damping(lam, start)
    try:
        return NullSpacePosture(np.asarray(D), np.asarray(K), q_home, ns.projector, lam)
    except (GainError, ShapeError) as exc:
        raise type(exc)(f"controller.null_space: {exc}") from None
