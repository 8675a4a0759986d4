"""Constant linear coupling between actuated coordinates and Pinocchio tree coordinates.

A closed-chain device such as the PHANToM is modelled as a kinematic tree whose joint
coordinates are a constant linear function of the actuated coordinates θ::

    q_tree = G θ,   G of shape (nv_tree, n)

The coupling is declared inside the URDF as a custom top-level element, which urdfdom
(Pinocchio) and yourdfpy both ignore::

    <phantom_ctrl_coupling>
      <actuated name="theta1"/>                     <!-- one per column of G, in order -->
      <joint name="yaw" coefficients="1 0 0"/>      <!-- one per movable tree joint: its row -->
      ...
      <armature joint="shoulder" value="4.5e-5"/>   <!-- optional [kg·m²] → model.armature -->
    </phantom_ctrl_coupling>

A URDF without the element is an ordinary serial robot: G = I over its movable joints and the
actuated names are the joint names. Rows of G are placed by joint *name*, at the joint's
``idx_v`` (Pinocchio orders joints by its own tree walk, not by URDF order).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from phantom_ctrl.errors import ModelError
from phantom_ctrl.model.terms import readonly

__all__ = [
    "COUPLING_TAG",
    "CouplingSpec",
    "Coupling",
    "parse_coupling",
    "build_coupling",
    "movable_joint_names",
    "apply_armature",
    "CoordinateMap",
]

COUPLING_TAG = "phantom_ctrl_coupling"


@dataclass(frozen=True)
class CouplingSpec:
    """The coupling element as declared in a URDF, before it is matched to a model.

    Attributes:
        actuated_names: Names of the actuated coordinates (columns of G), in order.
        rows: Tree joint name → its row of G (coefficients on the actuated coordinates).
        armature: Tree joint name → armature [kg·m²] (or [kg] for a prismatic joint).
    """

    actuated_names: tuple[str, ...]
    rows: dict[str, tuple[float, ...]] = field(default_factory=dict)
    armature: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class Coupling:
    """A coupling matched to a Pinocchio model.

    Attributes:
        G: Coupling matrix, shape (nv_tree, n), read-only; ``q_tree = G θ``.
        actuated_names: Names of the n actuated coordinates.
        armature: Tree joint name → armature value to put in ``model.armature``.
    """

    G: np.ndarray
    actuated_names: tuple[str, ...]
    armature: dict[str, float] = field(default_factory=dict)


def movable_joint_names(model: pin.Model) -> list[str]:
    """Names of the joints with at least one degree of freedom, in Pinocchio order."""
    return [model.names[j] for j in range(1, model.njoints) if model.joints[j].nv > 0]


def _floats(text: str | None, what: str, source: str) -> tuple[float, ...]:
    try:
        values = tuple(float(t) for t in (text or "").split())
    except ValueError:
        raise ModelError(f"{source}: {what} must be numbers, got {text!r}") from None
    if not values or not all(np.isfinite(values)):
        raise ModelError(f"{source}: {what} must be finite numbers, got {text!r}")
    return values


def _spec_from_element(elem: ET.Element, source: str) -> CouplingSpec:
    actuated = tuple(a.get("name", "") for a in elem.findall("actuated"))
    if not actuated or "" in actuated or len(set(actuated)) != len(actuated):
        raise ModelError(f"{source}: <{COUPLING_TAG}> needs unique named <actuated> entries")
    rows: dict[str, tuple[float, ...]] = {}
    for j in elem.findall("joint"):
        name = j.get("name", "")
        if not name or name in rows:
            raise ModelError(f"{source}: <joint> entry {name!r} is unnamed or duplicated")
        coeffs = _floats(j.get("coefficients"), f"coefficients of joint {name!r}", source)
        if len(coeffs) != len(actuated):
            raise ModelError(
                f"{source}: joint {name!r} has {len(coeffs)} coefficients, "
                f"expected {len(actuated)} (one per <actuated>)"
            )
        rows[name] = coeffs
    armature: dict[str, float] = {}
    for a in elem.findall("armature"):
        name = a.get("joint", "")
        values = _floats(a.get("value"), f"armature of joint {name!r}", source)
        if not name or len(values) != 1 or values[0] < 0.0:
            raise ModelError(f"{source}: armature {name!r} must name a joint and be one value >= 0")
        armature[name] = values[0]
    return CouplingSpec(actuated, rows, armature)


def parse_coupling(urdf_path: str | Path) -> CouplingSpec | None:
    """Read the ``<phantom_ctrl_coupling>`` element of a URDF file.

    Args:
        urdf_path: Path of the URDF file.

    Returns:
        The declared coupling, or None if the file has no such element.

    Raises:
        ModelError: If the file is not well-formed XML or the element is malformed.
    """
    source = str(urdf_path)
    try:
        root = ET.parse(source).getroot()
    except ET.ParseError as exc:
        raise ModelError(f"malformed URDF {source}: {exc}") from None
    elems = root.findall(COUPLING_TAG)
    if not elems:
        return None
    if len(elems) > 1:
        raise ModelError(f"{source}: more than one <{COUPLING_TAG}> element")
    return _spec_from_element(elems[0], source)


def _identity(model: pin.Model) -> Coupling:
    return Coupling(readonly(np.eye(model.nv)), tuple(movable_joint_names(model)))


def build_coupling(model: pin.Model, spec: CouplingSpec | None) -> Coupling:
    """Build the coupling matrix G for a model, placing rows by joint name.

    Args:
        model: The Pinocchio tree model.
        spec: The declared coupling, or None for G = I (ordinary serial robot).

    Returns:
        The matched coupling.

    Raises:
        ModelError: If a movable joint is not listed, a listed joint does not exist or is not
            a 1-dof joint, or G does not have full column rank.
    """
    if spec is None:
        return _identity(model)
    movable = movable_joint_names(model)
    missing = [n for n in movable if n not in spec.rows]
    unknown = [n for n in list(spec.rows) + list(spec.armature) if n not in movable]
    if missing:
        raise ModelError(f"coupling does not list movable joint(s) {missing}")
    if unknown:
        raise ModelError(f"coupling names unknown or fixed joint(s) {unknown}; movable: {movable}")
    G = np.zeros((model.nv, len(spec.actuated_names)))
    for name, coeffs in spec.rows.items():
        joint = model.joints[model.getJointId(name)]
        if joint.nv != 1:
            raise ModelError(f"coupled joint {name!r} must have 1 dof, has {joint.nv}")
        G[joint.idx_v] = coeffs
    if np.linalg.matrix_rank(G) < G.shape[1]:
        raise ModelError(f"coupling matrix G {G.shape} does not have full column rank")
    return Coupling(readonly(G), spec.actuated_names, dict(spec.armature))


def apply_armature(model: pin.Model, armature: dict[str, float]) -> None:
    """Write declared armature values into ``model.armature`` (in place), by joint name.

    Args:
        model: The Pinocchio model to modify.
        armature: Joint name → armature [kg·m²].
    """
    values = np.array(model.armature, dtype=float)
    for name, value in armature.items():
        values[model.joints[model.getJointId(name)].idx_v] = value
    model.armature = values


class CoordinateMap:
    """Maps actuated coordinates θ to Pinocchio tree coordinates and projects back with Gᵀ.

    Supports 1-dof joints only: revolute and prismatic (nq = 1) and continuous revolute
    joints (nq = 2, configuration (cos, sin)).

    Args:
        model: The Pinocchio tree model.
        G: Coupling matrix, shape (nv_tree, n), finite and of full column rank.

    Raises:
        ModelError: On an unsupported joint or a bad G.
    """

    def __init__(self, model: pin.Model, G: np.ndarray):
        G = np.array(G, dtype=float)
        nt = model.nv
        if G.ndim != 2 or G.shape[0] != nt or not np.all(np.isfinite(G)):
            raise ModelError(f"G must be a finite ({nt}, n) matrix, got shape {G.shape}")
        if np.linalg.matrix_rank(G) < G.shape[1]:
            raise ModelError(f"coupling matrix G {G.shape} does not have full column rank")
        self.G, self.GT = readonly(G), readonly(G.T.copy())
        self.identity = G.shape == (nt, nt) and np.array_equal(G, np.eye(nt))
        self.nq = model.nq
        lin_q: list[int] = []
        lin_v: list[int] = []
        cs_q: list[int] = []
        cs_v: list[int] = []
        for j in range(1, model.njoints):
            jm = model.joints[j]
            if jm.nv != 1 or jm.nq not in (1, 2):
                raise ModelError(
                    f"joint {model.names[j]!r} ({jm.shortname()}) is not supported: "
                    "only 1-dof revolute, prismatic and continuous joints are"
                )
            (lin_q if jm.nq == 1 else cs_q).append(jm.idx_q)
            (lin_v if jm.nq == 1 else cs_v).append(jm.idx_v)
        self._lin_q, self._lin_v = np.array(lin_q, np.intp), np.array(lin_v, np.intp)
        self._cs_q, self._cs_v = np.array(cs_q, np.intp), np.array(cs_v, np.intp)

    def tree(self, X: np.ndarray) -> np.ndarray:
        """Tree coordinates/velocities G x for a stack (B, n) → (B, nv_tree)."""
        return X if self.identity else X @ self.GT

    def config(self, Q: np.ndarray) -> np.ndarray:
        """Pinocchio configurations (B, nq) from actuated positions (B, n)."""
        Qv = self.tree(Q)
        if not self._cs_q.size:
            return Qv
        Qc = np.empty((Qv.shape[0], self.nq))
        Qc[:, self._lin_q] = Qv[:, self._lin_v]
        Qc[:, self._cs_q] = np.cos(Qv[:, self._cs_v])
        Qc[:, self._cs_q + 1] = np.sin(Qv[:, self._cs_v])
        return Qc

    def vec(self, X: np.ndarray) -> np.ndarray:
        """Gᵀ x for a stack of tree vectors, the last axis of size nv_tree."""
        return X if self.identity else X @ self.G

    def mat(self, X: np.ndarray) -> np.ndarray:
        """Gᵀ X G for a stack of tree matrices (B, nv_tree, nv_tree)."""
        return X if self.identity else self.GT @ X @ self.G

    def actuated_limits(self, model: pin.Model) -> tuple[np.ndarray, ...]:
        """Position, velocity and effort limits of each actuated coordinate.

        Coordinate i takes the limits of the tree joint whose G row is the unit row e_i
        (first one, in Pinocchio order); without such a joint, or for a continuous joint's
        position, the limit is infinite. A URDF that states no range (lower ≥ upper, e.g. the
        0/0 of an omitted ``<limit>``) or a zero velocity/effort limit means "unlimited".

        Returns:
            Read-only (lower [rad], upper [rad], velocity [rad/s], effort [N·m]), each (n,).
        """
        n = self.G.shape[1]
        lo, hi, vel, eff = -np.full(n, np.inf), *np.full((3, n), np.inf)
        by_v = {model.joints[j].idx_v: model.joints[j] for j in range(1, model.njoints)}
        for i in range(n):
            unit = np.flatnonzero(np.all(self.G == np.eye(n)[i], axis=1))
            if unit.size == 0:
                continue
            joint = by_v[int(unit[0])]
            lower, upper = (model.lowerPositionLimit[joint.idx_q],
                            model.upperPositionLimit[joint.idx_q])
            if joint.nq == 1 and lower < upper:
                lo[i], hi[i] = lower, upper
            if model.velocityLimit[joint.idx_v] > 0:
                vel[i] = model.velocityLimit[joint.idx_v]
            if model.effortLimit[joint.idx_v] > 0:
                eff[i] = model.effortLimit[joint.idx_v]
        return readonly(lo), readonly(hi), readonly(vel), readonly(eff)
