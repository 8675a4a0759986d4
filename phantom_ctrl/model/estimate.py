"""The controller's "hat" model: the estimate M̂, Ŝ, ĝ that controllers and observers use.

Three kinds, all behind :meth:`EstimateModel.terms`:

* the paper's model-error level e (§II-E): Ŝ = (1 − e)·S, ĝ = (1 − e)·g, M̂ fixed
  (1e-3·I for the Phantom) — :meth:`EstimateModel.scaled`;
* a parameter perturbation: per-body mass and inertia scaled by seeded random factors, so the
  estimate is a physically consistent robot of its own — :meth:`EstimateModel.perturbed`;
* an identified model (a RobotModel built from an identification result) —
  :meth:`EstimateModel.from_robot`, optionally with the identified joint friction
  (:class:`JointFriction`: viscous, Coulomb with a smooth sign, offset), which then is part of
  the model: Ŝq̇ gains F_v q̇ + F_c tanh(q̇/ε) and ĝ the offset.

Kinematics (J, J̇·v, x, ẋ) are always those of the true robot: the model error is dynamic only.
"""

from __future__ import annotations

import math
from collections import namedtuple
from dataclasses import dataclass, field

import numpy as np
from pydantic import Field

from phantom_ctrl.components import Strict
from phantom_ctrl.errors import GainError
from phantom_ctrl.jit import njit
from phantom_ctrl.model.robot import RobotModel
from phantom_ctrl.model.terms import DynamicsTerms, readonly

__all__ = ["PerturbationCfg", "EstimateCfg", "EstimateModel", "JointFriction", "EstimateScaling",
           "scale_terms"]

#: What the estimate makes of a robot's C q̇ and g, as arrays: the scale k = 1 − e, and the
#: identified joint friction when ``fric`` (viscous f_v, Coulomb f_c with the smooth sign's
#: ε f_eps, 0 = the sign; offset f_o; zeros otherwise).
EstimateScaling = namedtuple("EstimateScaling", "k fric f_v f_c f_o f_eps")


@njit(cache=True, _nrt=False, inline="always")
def scale_terms(es, Cv, g, v, Sh, gh):  # pragma: no cover - compiled
    """Ŝq̇ = k C q̇ (+ F_v q̇ + F_c s(q̇)) and ĝ = k g (+ offset) of one run into Sh, gh [N·m].

    ``es``: anything with the fields of :data:`EstimateScaling` (the compiled loop's estimate
    bundle has them); ``Cv``, ``g``: the robot's terms the estimate scales, at the velocity v.
    The estimate's one definition: the loop, the estimator and :meth:`EstimateModel.terms`.
    """
    k = es.k
    for i in range(v.shape[0]):
        Sh[i], gh[i] = k * Cv[i], k * g[i]
    if es.fric:  # the identified joint friction is part of the estimate model
        for i in range(v.shape[0]):
            s = math.tanh(v[i] / es.f_eps) if es.f_eps > 0.0 else (
                1.0 if v[i] > 0.0 else (-1.0 if v[i] < 0.0 else 0.0))
            Sh[i] += es.f_v[i] * v[i] + es.f_c[i] * s
            gh[i] += es.f_o[i]


@njit(cache=True)
def _scale_batch(es, Cv, g, v, Sh, gh):  # pragma: no cover - compiled
    for b in range(v.shape[0]):
        scale_terms(es, Cv[b], g[b], v[b], Sh[b], gh[b])


def _scale_python(es, Cv, g, v, Sh, gh):
    """:func:`_scale_batch` as Python: the same step, run without compiling it."""
    step = getattr(scale_terms, "py_func", scale_terms)
    for b in range(v.shape[0]):
        step(es, Cv[b], g[b], v[b], Sh[b], gh[b])


class PerturbationCfg(Strict):
    """Per-body mass/inertia factors drawn from U(1 − spread, 1 + spread)."""

    spread: float = Field(0.1, ge=0, lt=1)
    seed: int = Field(0, ge=0)


class EstimateCfg(Strict):
    """The controller's model: paper error level e, constant M̂ diagonal [kg·m²], or others."""

    model_error: float = Field(0.1, ge=0, le=1)
    mass_matrix: float | None = Field(1e-3, gt=0)
    perturbation: PerturbationCfg | None = None
    identified: str | None = None
    # identified: an identified-model file, or a learn folder (its identified.yaml);
    # friction: the identified friction is part of the model (None: yes for a learn folder)
    friction: bool | None = None


@dataclass(frozen=True)
class JointFriction:
    """Identified joint friction in the estimate model, per actuated joint.

    τ_f = F_v q̇ + F_c s(q̇) + offset, s = tanh(q̇/ε) (sign(q̇) when ε is None).

    Attributes:
        viscous: F_v (n,) [N·m·s/rad].
        coulomb: F_c (n,) [N·m].
        offset: Constant torque (n,) [N·m] (also what an asymmetric Coulomb level leaves).
        smooth_velocity: ε [rad/s], or None for the sign.
    """

    viscous: np.ndarray
    coulomb: np.ndarray
    offset: np.ndarray
    smooth_velocity: float | None = None

    @classmethod
    def from_section(cls, section: dict, n: int, source: str) -> JointFriction:
        """From an identified-model file's ``friction`` section (absent kinds: zeros)."""
        values = []
        for kind in ("viscous", "coulomb", "offset"):
            raw = section.get(kind)
            a = np.zeros(n) if raw is None else np.array(raw, dtype=float).reshape(-1)
            if a.shape != (n,) or not np.all(np.isfinite(a)):
                raise GainError(f"{source}: friction.{kind} needs {n} finite values")
            values.append(readonly(a))
        eps = section.get("smooth_velocity")
        return cls(values[0], values[1], values[2], None if eps is None else float(eps))

    def torque(self, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(velocity-dependent part, offset) [N·m] at the velocities v (B, n)."""
        eps = self.smooth_velocity
        s = np.sign(v) if eps is None else np.tanh(v / eps)
        return self.viscous * v + self.coulomb * s, np.broadcast_to(self.offset, v.shape)


@dataclass(frozen=True)
class EstimateModel:
    """Estimate model used by controllers and observers.

    Attributes:
        model_error: Paper's error level e in [0, 1]; Ŝ = (1 − e)S, ĝ = (1 − e)g.
        M_hat: Constant estimated inertia (n, n) [kg·m²], or None to use the model's own M.
        robot: A separate robot model for the estimate (perturbed or identified), or None to
            scale the true plant's terms.
        friction: Identified joint friction added to Ŝq̇ (velocity part) and ĝ (offset), or
            None.
    """

    model_error: float = 0.0
    M_hat: np.ndarray | None = None
    robot: RobotModel | None = None
    friction: JointFriction | None = None
    # the read-only M̂ views per batch size and the scaling arrays, made once
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not 0.0 <= self.model_error <= 1.0:
            raise GainError(f"model_error must be in [0, 1], got {self.model_error}")
        if self.M_hat is not None:
            M = np.array(self.M_hat, dtype=float)
            if M.ndim != 2 or M.shape[0] != M.shape[1]:
                raise GainError(f"M_hat must be a square matrix, got shape {M.shape}")
            if not np.allclose(M, M.T) or np.linalg.eigvalsh(M).min() <= 0:
                raise GainError("M_hat must be symmetric positive definite")
            object.__setattr__(self, "M_hat", readonly(M))

    @classmethod
    def scaled(
        cls, n: int, model_error: float = 0.1, mass_matrix: float | None = 1e-3
    ) -> EstimateModel:
        """The paper's estimate: Ŝ = (1 − e)S, ĝ = (1 − e)g, M̂ = mass_matrix·I.

        Args:
            n: Number of actuated joints.
            model_error: Error level e in [0, 1] (0.1 = 10 %).
            mass_matrix: Diagonal of the constant M̂ [kg·m²] (paper: 1e-3); None keeps the true
                M, so that only Ŝ and ĝ carry the error.
        """
        M_hat = None if mass_matrix is None else float(mass_matrix) * np.eye(n)
        return cls(model_error=model_error, M_hat=M_hat)

    @classmethod
    def perturbed(
        cls, robot: RobotModel, spread: float, seed: int, mass_matrix: float | None = None
    ) -> EstimateModel:
        """A physically consistent estimate with per-body factors drawn from U(1 − s, 1 + s).

        Args:
            robot: The true robot.
            spread: Relative spread s in [0, 1).
            seed: Seed of the random factors.
            mass_matrix: Optional constant M̂ diagonal [kg·m²] overriding the perturbed M.
        """
        if not 0.0 <= spread < 1.0:
            raise GainError(f"perturbation spread must be in [0, 1), got {spread}")
        rng = np.random.default_rng(seed)
        factors = rng.uniform(1.0 - spread, 1.0 + spread, size=len(robot.body_names))
        M_hat = None if mass_matrix is None else float(mass_matrix) * np.eye(robot.nv)
        return cls(M_hat=M_hat, robot=robot.with_scaled_inertias(factors))

    @classmethod
    def from_robot(cls, robot: RobotModel, mass_matrix: float | None = None,
                   friction: JointFriction | None = None) -> EstimateModel:
        """Use another robot model (e.g. an identified one, with its friction) as the estimate."""
        M_hat = None if mass_matrix is None else float(mass_matrix) * np.eye(robot.nv)
        return cls(M_hat=M_hat, robot=robot, friction=friction)

    def scaling(self, n: int) -> EstimateScaling:
        """The estimate's scale and friction for n joints, as arrays (:func:`scale_terms`)."""
        fr, zero = self.friction, np.zeros(n)
        if fr is None:
            return EstimateScaling(1.0 - self.model_error, False, zero, zero, zero, 0.0)
        f_v, f_c, f_o = (np.ascontiguousarray(a, dtype=float)
                         for a in (fr.viscous, fr.coulomb, fr.offset))
        return EstimateScaling(1.0 - self.model_error, True, f_v, f_c, f_o,
                               float(fr.smooth_velocity or 0.0))

    def inertia(self, q: np.ndarray, true_M: np.ndarray) -> np.ndarray:
        """M̂ (n, n) [kg·m²] at one posture q (n,) [rad], as :meth:`terms` has it.

        The constant M̂, else the inertia of the robot the estimate scales: its own
        (perturbed, identified) robot's M(q), or the true robot's ``true_M`` (n, n) at q. No
        other term is evaluated (the derived gains need M̂ alone).
        """
        if self.M_hat is not None:
            return self.M_hat
        return np.asarray(true_M) if self.robot is None else np.asarray(self.robot.mass_matrix(q))

    def terms(self, q: np.ndarray, v: np.ndarray, true: DynamicsTerms,
              compiled: bool = True) -> DynamicsTerms:
        """Estimate-model terms at the states (B, n), given the true plant's terms there.

        ``compiled=False`` runs the scaling's compiled step as Python: for a few states once
        (the initial states of a compiled run), where its first compilation would cost more.
        """
        src = true if self.robot is None else self.robot.terms(q, v)
        k = 1.0 - self.model_error
        B, n = true.Cv.shape
        if self.M_hat is not None:
            M = self._cache.get(B)  # the read-only (B, n, n) view, made once per batch size
            if M is None:
                M = self._cache[B] = np.broadcast_to(self.M_hat, (B, n, n))
        else:
            M = src.M
        C = src.C if k == 1.0 or src.C is None else readonly(k * src.C)  # (Coriolis matrix)
        if k == 1.0 and self.friction is None:
            Cv, g = src.Cv, src.g
        else:
            sc = self._cache.get("scaling")
            if sc is None:
                sc = self._cache["scaling"] = self.scaling(n)
            Cv, g = np.empty((B, n)), np.empty((B, n))
            Cs, gs, vs = (np.ascontiguousarray(np.broadcast_to(a, (B, n)), dtype=float)
                          for a in (src.Cv, src.g, v))
            (_scale_batch if compiled else _scale_python)(sc, Cs, gs, vs, Cv, g)
            Cv, g = readonly(Cv), readonly(g)
        return DynamicsTerms(
            M=M, Cv=Cv, g=g, J=true.J, Jdot_v=true.Jdot_v, x=true.x, xdot=true.xdot, C=C
        )
