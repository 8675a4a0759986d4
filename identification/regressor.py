"""The joint-torque regressor in actuated coordinates: τ_θ = W(θ, θ̇, θ̈) π (docs/algorithms.md §7).

Columns, in order:

* inertial: Pinocchio's ``computeJointTorqueRegressor`` on the tree (q_tree = Gθ, v_tree = Gθ̇,
  a_tree = Gθ̈, exact since G is constant), projected with Gᵀ; 10 parameters per body
  ``[m, mx, my, mz, ixx, ixy, iyy, ixz, iyz, izz]`` (inertia about the joint-frame origin);
* armature: the regressor omits ``model.armature``; for each tree joint j with armature, the
  column Gᵀ e_j (Gθ̈)_j (``armature="identify"``), or the known torque Gᵀ diag(arm) G θ̈ is
  subtracted from the measurements (``armature="known"``, see :meth:`Regressor.known_torque`);
* friction in actuated coordinates: viscous diag(θ̇), Coulomb diag(sign θ̇) (or diag(tanh(θ̇/ε))
  with a known ε), constant offsets.

``inertial="nonzero"`` keeps only the inertial parameters that are nonzero in the nominal model
(structural zeros from the URDF's symmetry are fixed at 0); ``"full"`` keeps all 10 per body.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import pinocchio as pin

from phantom_ctrl.errors import ConfigError, ShapeError
from phantom_ctrl.model.coupling import CoordinateMap, movable_joint_names
from phantom_ctrl.model.identified import INERTIAL_FIELDS, standard_parameters
from phantom_ctrl.model.robot import RobotModel

__all__ = ["FrictionTerms", "Regressor"]

_UNITS = {"m": "kg", "mx": "kg·m", "my": "kg·m", "mz": "kg·m"}
_FRICTION_UNITS = {"viscous": "N·m·s/rad", "coulomb": "N·m", "offset": "N·m"}


@dataclass(frozen=True)
class FrictionTerms:
    """Which friction columns the regressor carries (actuated coordinates).

    Attributes:
        viscous: Viscous column θ̇_i [N·m·s/rad].
        coulomb: Coulomb column sign(θ̇_i) [N·m].
        offset: Constant torque offset column [N·m].
        smooth_velocity: If given, ε [rad/s] of the smooth sign tanh(θ̇/ε) used instead.
    """

    viscous: bool = True
    coulomb: bool = True
    offset: bool = False
    smooth_velocity: float | None = None

    def __post_init__(self) -> None:
        eps = self.smooth_velocity
        if eps is not None and not (np.isfinite(eps) and eps > 0):
            raise ConfigError(f"friction smooth_velocity must be > 0 [rad/s], got {eps!r}")

    @property
    def kinds(self) -> tuple[str, ...]:
        """The enabled friction kinds, in column order."""
        on = {"viscous": self.viscous, "coulomb": self.coulomb, "offset": self.offset}
        return tuple(k for k, v in on.items() if v)

    def sign(self, v: np.ndarray) -> np.ndarray:
        """Coulomb column: the sign of v, or tanh(v/ε) when smooth; same shape as v."""
        eps = self.smooth_velocity
        return np.sign(v) if eps is None else np.tanh(v / eps)


class Regressor:
    """Torque regressor of a robot in actuated coordinates, with named standard parameters.

    Args:
        robot: The robot (its nominal parameters are the reference π_ref).
        friction: Friction columns.
        inertial: ``"full"`` (10 per body) or ``"nonzero"`` (nonzero nominal ones only).
        armature: ``"identify"`` (columns for joints with nominal armature) or ``"known"``.

    Raises:
        ConfigError: On an unknown option.
    """

    def __init__(
        self,
        robot: RobotModel,
        friction: FrictionTerms | None = None,
        inertial: Literal["full", "nonzero"] = "full",
        armature: Literal["identify", "known"] = "identify",
    ):
        if inertial not in ("full", "nonzero"):
            raise ConfigError(f"inertial must be 'full' or 'nonzero', got {inertial!r}")
        if armature not in ("identify", "known"):
            raise ConfigError(f"armature must be 'identify' or 'known', got {armature!r}")
        self.robot = robot
        self.friction = FrictionTerms() if friction is None else friction
        self.armature_mode = armature
        self._model = robot.pin_model
        self._data = self._model.createData()
        self._map = CoordinateMap(self._model, robot.G)
        self._G = np.array(robot.G)
        joints = movable_joint_names(self._model)
        all_inertial = [f"{j}.{f}" for j in joints for f in INERTIAL_FIELDS]
        ref = standard_parameters(robot, all_inertial)
        keep = np.ones(ref.size, bool) if inertial == "full" else ref != 0.0
        self._inertial_cols = np.flatnonzero(keep)
        arm = np.asarray(self._model.armature, dtype=float)
        self._arm_idx = np.flatnonzero(arm != 0.0) if armature == "identify" else np.array([], int)
        arm_names = [f"armature.{self._tree_joint(int(i))}" for i in self._arm_idx]
        fric_names = [f"{k}.{c}" for k in self.friction.kinds for c in robot.actuated_names]
        self.names: tuple[str, ...] = tuple(
            [all_inertial[i] for i in self._inertial_cols] + arm_names + fric_names
        )
        self.n_inertial = int(self._inertial_cols.size + self._arm_idx.size)
        self.reference = standard_parameters(robot, self.names)
        self.reference.setflags(write=False)

    def _tree_joint(self, idx_v: int) -> str:
        m = self._model
        return next(m.names[j] for j in range(1, m.njoints) if m.joints[j].idx_v == idx_v)

    @property
    def nv(self) -> int:
        """Number of actuated coordinates n."""
        return self.robot.nv

    @property
    def n_params(self) -> int:
        """Number of modelled standard parameters p."""
        return len(self.names)

    @property
    def units(self) -> tuple[str, ...]:
        """SI unit of each standard parameter."""
        out = []
        for name in self.names:
            head, _, tail = name.rpartition(".")
            out.append(_FRICTION_UNITS.get(head) or _UNITS.get(tail, "kg·m²"))
        return tuple(out)

    def _check(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> tuple[np.ndarray, ...]:
        arrs = [np.atleast_2d(np.asarray(x, dtype=float)) for x in (q, v, a)]
        if any(x.shape != arrs[0].shape or x.shape[1] != self.nv for x in arrs):
            raise ShapeError(
                f"q, v, a must share a shape (K, {self.nv}), got {[np.shape(x) for x in (q, v, a)]}"
            )
        if not all(np.all(np.isfinite(x)) for x in arrs):
            raise ShapeError("q, v or a contains NaN or inf")
        return tuple(arrs)

    def matrix(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Regressor per sample, τ_k = W_k π.

        Args:
            q: Actuated positions, shape (K, n) [rad].
            v: Actuated velocities, shape (K, n) [rad/s].
            a: Actuated accelerations, shape (K, n) [rad/s²].

        Returns:
            W of shape (K, n, p).
        """
        Q, V, A = self._check(q, v, a)
        Qc, Vt, At = self._map.config(Q), self._map.tree(V), self._map.tree(A)
        m, d, cols = self._model, self._data, self._inertial_cols
        K, n = Q.shape
        W = np.empty((K, n, self.n_params))
        GT = self._G.T
        for k in range(K):
            Y = pin.computeJointTorqueRegressor(m, d, Qc[k], Vt[k], At[k])
            W[k, :, : cols.size] = GT @ Y[:, cols]
        c = cols.size
        for j in self._arm_idx:
            W[:, :, c] = At[:, j, None] * self._G[j][None, :]
            c += 1
        eye = np.eye(n)
        for kind in self.friction.kinds:
            col = {"viscous": V, "coulomb": self.friction.sign(V), "offset": np.ones_like(V)}[kind]
            W[:, :, c : c + n] = col[:, :, None] * eye[None]
            c += n
        return W

    def known_torque(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Torque of the nominal armature not carried by columns, Gᵀ diag(arm) G θ̈ [N·m] (K, n).

        Zero with ``armature="identify"``; subtract it from measured torques otherwise.
        """
        _, _, A = self._check(q, v, a)
        if self.armature_mode == "identify":
            return np.zeros_like(A)
        arm = np.asarray(self._model.armature, dtype=float)
        return (self._map.tree(A) * arm) @ self._G

    def __repr__(self) -> str:
        return f"Regressor({self.robot.name!r}, p={self.n_params}, inertial={self.n_inertial})"
