"""Virtual fixtures: stiff unilateral obstacles in the task frame (§II-E of the paper)."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Literal

import numpy as np
from pydantic import Field

from phantom_ctrl.components import DISTURBANCES, Strict, Vec3
from phantom_ctrl.disturbances._common import (
    as_vector3,
    nonnegative,
    task_force_torque,
    unit_vector,
)
from phantom_ctrl.disturbances.base import Effect, Lowered, LoweringContext
from phantom_ctrl.errors import ConfigError, ShapeError
from phantom_ctrl.jit import njit
from phantom_ctrl.model.terms import DynamicsTerms, readonly

__all__ = ["VirtualFixtureCfg", "VirtualFixture", "HalfSpace", "Box", "FixtureRegion",
           "fixture_depth", "fixture_force", "HALFSPACE", "BOX"]

#: The compiled geometry kinds: a half-space (a = unit exit normal n, off = p·n) or a box
#: (a = lower, b = upper corner).
HALFSPACE, BOX = 0, 1


@njit(cache=True, _nrt=False)
def fixture_depth(kind, a, b, off, x, normal):  # pragma: no cover - compiled
    """Penetration depth δ ≥ 0 [m] of the point x, and its unit exit normal into ``normal``.

    Half-space: δ = max(0, p·n − x·n), normal n. Box: the distance to the nearest face (ties
    to the first of −x, −y, −z, +x, +y, +z), 0 outside, normal that face's outward axis.
    """
    if kind == HALFSPACE:
        for i in range(3):
            normal[i] = a[i]
        return max(off - (x[0] * a[0] + x[1] * a[1] + x[2] * a[2]), 0.0)
    face, depth = 0, x[0] - a[0]
    for f in range(1, 6):
        d = x[f] - a[f] if f < 3 else b[f - 3] - x[f - 3]
        if d < depth:
            face, depth = f, d
    for i in range(3):
        normal[i] = -1.0 if face == i else (1.0 if face == i + 3 else 0.0)
    return max(depth, 0.0)


@njit(cache=True, _nrt=False)
def fixture_force(geometry, gains, x, xd, F):  # pragma: no cover - compiled
    """Contact force F = max(0, k δ − d ẋ·n) n [N] into F; returns whether the point touches.

    ``geometry`` = (kind, a, b, off) of :func:`fixture_depth`, ``gains`` = (k [N/m],
    d [N·s/m]); F is only written when it touches.
    """
    kind, a, b, off = geometry
    k, d = gains
    depth = fixture_depth(kind, a, b, off, x, F)
    if not depth > 0.0:
        return False
    fn = max(k * depth - d * (xd[0] * F[0] + xd[1] * F[1] + xd[2] * F[2]), 0.0)
    for i in range(3):
        F[i] *= fn
    return True


@njit(cache=True)
def _depth_batch(kind, a, b, off, X):  # pragma: no cover - compiled
    depth, normal = np.empty(X.shape[0]), np.empty((X.shape[0], 3))
    for i in range(X.shape[0]):
        depth[i] = fixture_depth(kind, a, b, off, X[i], normal[i])
    return depth, normal


@njit(cache=True)
def _force_batch(kind, a, b, off, k, d, X, XD):  # pragma: no cover - compiled
    F = np.zeros((X.shape[0], 3))
    for i in range(X.shape[0]):
        if not fixture_force((kind, a, b, off), (k, d), X[i], XD[i], F[i]):
            F[i] = 0.0
    return F


@dataclass(frozen=True)
class FixtureRegion:
    """Geometry of an obstacle, for plots and Meshcat.

    Attributes:
        kind: ``"halfspace"`` or ``"box"``.
        point: A point on the half-space boundary, shape (3,) [m], or None.
        normal: Unit outward normal of the half-space (into free space), shape (3,), or None.
        lower: Lower corner of the box, shape (3,) [m], or None.
        upper: Upper corner of the box, shape (3,) [m], or None.
    """

    kind: str
    point: np.ndarray | None = None
    normal: np.ndarray | None = None
    lower: np.ndarray | None = None
    upper: np.ndarray | None = None


class VirtualFixture(ABC):
    """A stiff obstacle that pushes the end effector out with a unilateral spring-damper.

    With penetration depth δ ≥ 0 and unit exit normal n (out of the obstacle into free space),
    the contact force on the end effector is::

        f_n = max(0, k δ − d ẋ·n)  if δ > 0, else 0;      F = f_n n

    The damper resists motion into the obstacle (ẋ·n < 0 adds to the spring) and out of it;
    the clamp at 0 keeps the force from ever pulling the end effector in when it leaves fast.
    The force is continuous at the boundary in position (k δ → 0). It uses the true plant's
    end-effector position and velocity (``terms.x``, ``terms.xdot``) and returns
    ``Effect(contact=True)``.

    Subclasses provide the geometry: :meth:`depth_normal` and :meth:`region`.

    Args:
        stiffness: Contact stiffness k [N/m].
        damping: Contact damping d [N·s/m].
        external: Label of the source (True: counts in τ_ext).

    Raises:
        GainError: If stiffness or damping is negative or not finite.
    """

    def __init__(self, stiffness: float = 2000.0, damping: float = 5.0, external: bool = True):
        self.stiffness = nonnegative(stiffness, "stiffness")
        self.damping = nonnegative(damping, "damping")
        self.external = bool(external)

    @abstractmethod
    def geometry(self) -> tuple[int, np.ndarray, np.ndarray, float]:
        """The compiled geometry (kind, a, b, off) of :func:`fixture_depth`."""

    def depth_normal(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Penetration depth (B,) [m] (0 outside) and unit exit normal (B, 3)."""
        x = np.asarray(x, dtype=float)
        if x.ndim != 2 or x.shape[1] != 3:
            raise ShapeError(f"x must have shape (B, 3), got {x.shape}")
        return _depth_batch(*self.geometry(), np.ascontiguousarray(x))

    @abstractmethod
    def region(self) -> FixtureRegion:
        """Describe the obstacle geometry."""

    def penetration(self, x: np.ndarray) -> np.ndarray:
        """Penetration depth δ ≥ 0 of the positions ``x`` (B, 3) [m]; shape (B,) [m]."""
        return self.depth_normal(np.asarray(x, dtype=float))[0]

    def contact_force(self, x: np.ndarray, xdot: np.ndarray) -> np.ndarray:
        """Contact force F = f_n n, shape (B, 3) [N].

        Args:
            x: End-effector positions, shape (B, 3) [m].
            xdot: End-effector velocities, shape (B, 3) [m/s].
        """
        kind, a, b, off = self.geometry()
        return _force_batch(kind, a, b, off, self.stiffness, self.damping,
                            np.ascontiguousarray(x, dtype=float),
                            np.ascontiguousarray(xdot, dtype=float))

    def lowered(self, context: LoweringContext) -> Lowered:
        """The compiled form: the fixture, evaluated on the state every substep."""
        return Lowered("fixture")

    def reset(self, rng: np.random.Generator) -> None:  # noqa: B027 (concrete no-op on purpose)
        """No internal state; nothing to do."""

    def apply(self, t: float, q: np.ndarray, v: np.ndarray, terms: DynamicsTerms) -> Effect:
        """Return τ = Jᵀ F of the contact force at the true end-effector state."""
        F = self.contact_force(terms.x, terms.xdot)
        return Effect(tau=task_force_torque(terms.J, F), force_task=F, contact=True)


class HalfSpace(VirtualFixture):
    """The half-space obstacle {x : (x − p)·n < 0}; free space is on the side n points to.

    Penetration δ = max(0, −(x − p)·n), exit normal n.

    Args:
        point: A point p on the boundary plane, shape (3,) [m].
        normal: Normal pointing OUT of the obstacle into free space, shape (3,); it is
            normalised to unit length (a zero vector raises ConfigError).
        stiffness: Contact stiffness k [N/m].
        damping: Contact damping d [N·s/m].
        external: Label of the source.
    """

    def __init__(
        self,
        point: np.ndarray | list[float],
        normal: np.ndarray | list[float],
        stiffness: float = 2000.0,
        damping: float = 5.0,
        external: bool = True,
    ):
        super().__init__(stiffness, damping, external)
        self.point = readonly(as_vector3(point, "point"))
        self.normal = readonly(unit_vector(normal, "normal"))
        self._offset = float(self.point @ self.normal)

    def geometry(self) -> tuple[int, np.ndarray, np.ndarray, float]:
        """(HALFSPACE, n, unused, p·n): depth max(0, −(x − p)·n), normal n."""
        return HALFSPACE, np.array(self.normal), np.zeros(3), self._offset

    def region(self) -> FixtureRegion:
        """The plane point and outward normal."""
        return FixtureRegion(kind="halfspace", point=self.point, normal=self.normal)


class Box(VirtualFixture):
    """An axis-aligned box obstacle lower < x < upper (task frame).

    Inside, the depth is the distance to the nearest face and the exit normal is that face's
    outward axis (±e_i); ties go to the first face in the order −x, −y, −z, +x, +y, +z.

    Args:
        lower: Lower corner, shape (3,) [m].
        upper: Upper corner, shape (3,) [m]; upper > lower on every axis.
        stiffness: Contact stiffness k [N/m].
        damping: Contact damping d [N·s/m].
        external: Label of the source.

    Raises:
        ConfigError: If upper <= lower on some axis.
    """


    def __init__(
        self,
        lower: np.ndarray | list[float],
        upper: np.ndarray | list[float],
        stiffness: float = 2000.0,
        damping: float = 5.0,
        external: bool = True,
    ):
        super().__init__(stiffness, damping, external)
        self.lower = readonly(as_vector3(lower, "lower"))
        self.upper = readonly(as_vector3(upper, "upper"))
        if np.any(self.upper <= self.lower):
            raise ConfigError(f"box needs upper > lower, got {self.lower} and {self.upper}")

    def geometry(self) -> tuple[int, np.ndarray, np.ndarray, float]:
        """(BOX, lower, upper, unused): depth to the nearest face, its outward axis."""
        return BOX, np.array(self.lower), np.array(self.upper), 0.0

    def region(self) -> FixtureRegion:
        """The box corners."""
        return FixtureRegion(kind="box", lower=self.lower, upper=self.upper)


class VirtualFixtureCfg(Strict):
    """Stiff obstacle in the task frame: half-space (point, outward normal) or box [m].

    Stiffness [N/m], damping [N·s/m]. Substeps: the default ``sim.substeps: 1`` resolves
    contact up to at least 2e4 N/m. Measured on the figure-eight run into the plane
    y = 10 mm (normal −y, 2000 N/m, NDOB compensation, 6.9 N peak): halving the substep
    (1 → 2) changes the peak contact force by 0.04 % (0.3 % without compensation, 0.13 %
    at 2e4 N/m), so no higher default is needed when a fixture is present
    (``tests/sim/test_contact.py``). Raise ``sim.substeps`` for stiffer obstacles, keeping
    the contact frequency √(k/m_x)·dt/substeps well below 1.
    """

    type: Literal["virtual_fixture"]
    shape: Literal["halfspace", "box"] = "halfspace"
    point: Vec3 | None = None
    normal: Vec3 | None = None
    lower: Vec3 | None = None
    upper: Vec3 | None = None
    stiffness: float = Field(2000.0, gt=0)
    damping: float = Field(5.0, ge=0)


@DISTURBANCES.register(VirtualFixtureCfg)
def _from_config(dc: VirtualFixtureCfg, robot, where: str):
    """The half-space or box the section describes."""
    if dc.shape == "halfspace":
        if dc.point is None or dc.normal is None:
            raise ConfigError(f"{where}: a halfspace needs 'point' and 'normal'")
        return HalfSpace(dc.point, dc.normal, stiffness=dc.stiffness, damping=dc.damping), 0.0
    if dc.lower is None or dc.upper is None:
        raise ConfigError(f"{where}: a box needs 'lower' and 'upper'")
    return Box(dc.lower, dc.upper, stiffness=dc.stiffness, damping=dc.damping), 0.0
