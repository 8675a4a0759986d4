"""A closed-form fast path for the PHANToM: the published Cavusoglu model, vectorised over runs.

For a batch of B states, :class:`PhantomAnalyticModel` evaluates M, C·v, g, J, J̇·v, x and ẋ
with one compiled loop over the states (:mod:`~phantom_ctrl.model.phantom_kernels`, the same
kernels the compiled simulation loop uses) instead of B Pinocchio passes. Its coefficients are
*read off the Pinocchio model it wraps* (so it follows the URDF, armature included) and the
closed form is checked against Pinocchio at construction: a URDF that does not have the
Phantom's structure raises :class:`ModelError`. Every other method, batches below
``min_batch`` (default 1: none) and all model variants (payload, perturbation) stay on
Pinocchio.

Closed form (docs/phantom-model.md §2, §4), θ = (θ1, θ2, θ3)::

    M11 = A0 + A2 cos 2θ2 + A3 cos 2θ3 + K cos θ2 sin θ3,  M22, M33 constant,
    M23 = −(K/2) sin(θ2 − θ3),  g2 = kg2 cos θ2,  g3 = kg3 sin θ3,
    r = l1 cos θ2 + l2 sin θ3,  x = (sin θ1 r, l2 − l2 cos θ3 + l1 sin θ2, −l1 + cos θ1 r).
"""

from __future__ import annotations

from dataclasses import astuple, dataclass

import numpy as np

from phantom_ctrl.errors import ModelError
from phantom_ctrl.jit import compile_level
from phantom_ctrl.model import phantom_kernels as kernels
from phantom_ctrl.model.robot import RobotModel
from phantom_ctrl.model.terms import DynamicsTerms

__all__ = ["PhantomAnalyticModel", "PhantomParameters"]


@dataclass(frozen=True)
class PhantomParameters:
    """The 8 base inertial combinations [kg·m², N·m] and the link lengths l1, l2 [m]."""

    A0: float
    A2: float
    A3: float
    K: float
    M22: float
    M33: float
    kg2: float
    kg3: float
    l1: float
    l2: float


def _fit(robot: RobotModel, rng: np.random.Generator) -> PhantomParameters:
    """Read the combinations off Pinocchio's M(θ), g(θ) and fk(θ) (least squares)."""
    Q = rng.uniform(-1.0, 1.0, (24, 3))
    M, g, x = robot.mass_matrix(Q), robot.gravity(Q), robot.fk(Q)
    c2, s3 = np.cos(Q[:, 1]), np.sin(Q[:, 2])
    A = np.stack([np.ones(24), np.cos(2 * Q[:, 1]), np.cos(2 * Q[:, 2]), c2 * s3], axis=1)
    A0, A2, A3, K = np.linalg.lstsq(A, M[:, 0, 0], rcond=None)[0]
    kg2 = np.linalg.lstsq(c2[:, None], g[:, 1], rcond=None)[0][0]
    kg3 = np.linalg.lstsq(s3[:, None], g[:, 2], rcond=None)[0][0]
    # y = l2 (1 − cos θ3) + l1 sin θ2
    L = np.stack([np.sin(Q[:, 1]), 1.0 - np.cos(Q[:, 2])], axis=1)
    l1, l2 = np.linalg.lstsq(L, x[:, 1], rcond=None)[0]
    values = (A0, A2, A3, K, M[0, 1, 1], M[0, 2, 2], kg2, kg3, l1, l2)
    return PhantomParameters(*(float(v) for v in values))


class PhantomAnalyticModel(RobotModel):
    """The Phantom RobotModel with a vectorised closed-form ``terms`` and ``task_motion``.

    Args:
        robot: The Pinocchio Phantom (e.g. :func:`~phantom_ctrl.model.loading.load_phantom`).
        min_batch: Batches smaller than this use Pinocchio (default 1: the closed form always).
        tol: Largest relative deviation from Pinocchio accepted at construction.

    Raises:
        ModelError: If the robot does not follow the Phantom's closed form.
    """

    def __init__(self, robot: RobotModel, min_batch: int = 1, tol: float = 1e-9):
        super().__init__(robot.pin_model, robot.G, robot.ee_frame, robot.task_frame,
                         robot.name, robot.urdf_path, robot.actuated_names)
        if self.nv != 3:
            raise ModelError(f"the analytic Phantom backend needs 3 joints, got {self.nv}")
        self.min_batch = int(min_batch)
        self.parameters = _fit(self, np.random.default_rng(0))
        # writable, as the compiled loop's copy is: Numba compiles a read-only array as
        # another type (the closed form twice); users get a read-only view
        self._p = np.array(astuple(self.parameters), dtype=float)
        self._verify(tol)

    def _verify(self, tol: float) -> None:
        rng = np.random.default_rng(1)
        Q, V = rng.uniform(-1.2, 1.2, (16, 3)), rng.uniform(-3.0, 3.0, (16, 3))
        with compile_level():  # the first call compiles the closed form (or loads the cache)
            ana = self._closed_form(Q, V)
        ref = super().terms_unchecked(Q, V)
        for name in ("M", "Cv", "g", "J", "Jdot_v", "x", "xdot"):
            a, b = getattr(ana, name), getattr(ref, name)
            err = np.abs(a - b).max() / max(np.abs(b).max(), 1e-12)
            if not err <= tol:
                raise ModelError(f"{self.name} does not follow the Phantom closed form "
                                 f"({name} differs by {err:.1e} relative)")

    def terms_unchecked(self, Q: np.ndarray, V: np.ndarray) -> DynamicsTerms:
        """Closed form for B ≥ ``min_batch``, Pinocchio below (see :meth:`RobotModel.terms`)."""
        if Q.shape[0] < self.min_batch:
            return super().terms_unchecked(Q, V)
        return self._closed_form(Q, V)

    def task_motion(
        self, q: np.ndarray, v: np.ndarray, a: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """x, ẋ = J v, ẍ = J a + J̇ v in the device frame, vectorised [m, m/s, m/s²]."""
        Q, V, A = (np.ascontiguousarray(z, dtype=float).reshape(-1, 3) for z in (q, v, a))
        with compile_level():
            x, J, Jdot_v, xdot = kernels.kinematics_batch(self._p, Q, V)
        return x, xdot, np.einsum("bij,bj->bi", J, A) + Jdot_v

    @property
    def parameter_vector(self) -> np.ndarray:
        """The parameters as the (10,) array the compiled kernels take (read-only)."""
        view = self._p.view()
        view.flags.writeable = False
        return view

    def _closed_form(self, Q: np.ndarray, V: np.ndarray) -> DynamicsTerms:
        Q, V = np.ascontiguousarray(Q, dtype=float), np.ascontiguousarray(V, dtype=float)
        M, Cv, g, x, J, Jdot_v, xdot = kernels.terms_batch(self._p, Q, V)
        for arr in (M, Cv, g, J, Jdot_v, x, xdot):
            arr.flags.writeable = False
        return DynamicsTerms(M=M, Cv=Cv, g=g, J=J, Jdot_v=Jdot_v, x=x, xdot=xdot)
