"""A closed-form fast path for the PHANToM: the published Cavusoglu model, vectorised over runs.

For a batch of B states, :class:`PhantomAnalyticModel` evaluates M, C·v, g, J, J̇·v, x and ẋ
with a few dozen NumPy operations on arrays of length B instead of B Pinocchio passes. Its
coefficients are *read off the Pinocchio model it wraps* (so it follows the URDF, armature
included) and the closed form is checked against Pinocchio at construction: a URDF that does
not have the Phantom's structure raises :class:`ModelError`. Every other method, small
batches (B < ``min_batch``, where Pinocchio is faster) and all model variants (payload,
perturbation) stay on Pinocchio.

Closed form (reference/phantom-model.md §2, §4), θ = (θ1, θ2, θ3)::

    M11 = A0 + A2 cos 2θ2 + A3 cos 2θ3 + K cos θ2 sin θ3,  M22, M33 constant,
    M23 = −(K/2) sin(θ2 − θ3),  g2 = kg2 cos θ2,  g3 = kg3 sin θ3,
    r = l1 cos θ2 + l2 sin θ3,  x = (sin θ1 r, l2 − l2 cos θ3 + l1 sin θ2, −l1 + cos θ1 r).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from phantom_ctrl.errors import ModelError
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
        min_batch: Batches smaller than this use Pinocchio (faster for a handful of states).
        tol: Largest relative deviation from Pinocchio accepted at construction.

    Raises:
        ModelError: If the robot does not follow the Phantom's closed form.
    """

    def __init__(self, robot: RobotModel, min_batch: int = 16, tol: float = 1e-9):
        super().__init__(robot.pin_model, robot.G, robot.ee_frame, robot.task_frame,
                         robot.name, robot.urdf_path, robot.actuated_names)
        if self.nv != 3:
            raise ModelError(f"the analytic Phantom backend needs 3 joints, got {self.nv}")
        self.min_batch = int(min_batch)
        self.parameters = _fit(self, np.random.default_rng(0))
        self._verify(tol)

    def _verify(self, tol: float) -> None:
        rng = np.random.default_rng(1)
        Q, V = rng.uniform(-1.2, 1.2, (16, 3)), rng.uniform(-3.0, 3.0, (16, 3))
        ref, ana = super().terms_unchecked(Q, V), self._closed_form(Q, V)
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
        Q, V, A = (np.asarray(z, dtype=float).reshape(-1, 3) for z in (q, v, a))
        x, J, Jdot_v = self._kinematics(Q, V)
        return x, np.einsum("bij,bj->bi", J, V), np.einsum("bij,bj->bi", J, A) + Jdot_v

    def _kinematics(self, Q: np.ndarray, V: np.ndarray):
        p = self.parameters
        s1, c1 = np.sin(Q[:, 0]), np.cos(Q[:, 0])
        s2, c2 = np.sin(Q[:, 1]), np.cos(Q[:, 1])
        s3, c3 = np.sin(Q[:, 2]), np.cos(Q[:, 2])
        w1, w2, w3 = V[:, 0], V[:, 1], V[:, 2]
        r = p.l1 * c2 + p.l2 * s3
        rd = -p.l1 * s2 * w2 + p.l2 * c3 * w3
        rdd = -p.l1 * c2 * w2**2 - p.l2 * s3 * w3**2  # at zero joint acceleration
        x = np.stack([s1 * r, p.l2 - p.l2 * c3 + p.l1 * s2, -p.l1 + c1 * r], axis=1)
        J = np.empty((Q.shape[0], 3, 3))
        J[:, 0] = np.stack([c1 * r, -p.l1 * s1 * s2, p.l2 * s1 * c3], axis=1)
        J[:, 1] = np.stack([np.zeros_like(r), p.l1 * c2, p.l2 * s3], axis=1)
        J[:, 2] = np.stack([-s1 * r, -p.l1 * c1 * s2, p.l2 * c1 * c3], axis=1)
        Jdot_v = np.stack([
            -s1 * w1**2 * r + 2 * c1 * w1 * rd + s1 * rdd,
            p.l2 * c3 * w3**2 - p.l1 * s2 * w2**2,
            -c1 * w1**2 * r - 2 * s1 * w1 * rd + c1 * rdd,
        ], axis=1)
        return x, J, Jdot_v

    def _closed_form(self, Q: np.ndarray, V: np.ndarray) -> DynamicsTerms:
        p = self.parameters
        t2, t3 = Q[:, 1], Q[:, 2]
        w1, w2, w3 = V[:, 0], V[:, 1], V[:, 2]
        s23, c23 = np.sin(t2 - t3), np.cos(t2 - t3)
        B = Q.shape[0]
        M = np.zeros((B, 3, 3))
        M[:, 0, 0] = (p.A0 + p.A2 * np.cos(2 * t2) + p.A3 * np.cos(2 * t3)
                      + p.K * np.cos(t2) * np.sin(t3))
        M[:, 1, 1], M[:, 2, 2] = p.M22, p.M33
        M[:, 1, 2] = M[:, 2, 1] = -0.5 * p.K * s23
        # C v from the Christoffel symbols of M (phantom-model.md §4.2), X2 = 8 A2, X3 = −8 A3
        a = -(8 * p.A2 * np.sin(2 * t2) + 4 * p.K * np.sin(t2) * np.sin(t3)) / 8
        b = (4 * p.K * np.cos(t2) * np.cos(t3) - 8 * p.A3 * np.sin(2 * t3)) / 8
        h = 0.5 * p.K * c23
        Cv = np.stack([2 * a * w1 * w2 + 2 * b * w1 * w3,
                       -a * w1**2 + h * w3**2,
                       -b * w1**2 - h * w2**2], axis=1)
        g = np.stack([np.zeros(B), p.kg2 * np.cos(t2), p.kg3 * np.sin(t3)], axis=1)
        x, J, Jdot_v = self._kinematics(Q, V)
        xdot = np.einsum("bij,bj->bi", J, V)
        for arr in (M, Cv, g, J, Jdot_v, x, xdot):
            arr.flags.writeable = False
        return DynamicsTerms(M=M, Cv=Cv, g=g, J=J, Jdot_v=Jdot_v, x=x, xdot=xdot)
