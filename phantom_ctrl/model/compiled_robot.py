"""The compiled rigid-body backend: any robot's terms from :mod:`~phantom_ctrl.model.rbd_kernels`.

:func:`rigid_body_arrays` reads a :class:`~phantom_ctrl.model.robot.RobotModel`'s Pinocchio
tree (joint placements, axes, inertias, armature, gravity, coupling G, end-effector and task
frames) into the plain arrays the compiled kernels take, and checks the kernels against
Pinocchio on random states (≤ ``tol`` relative on every term); :class:`CompiledRobotModel` is
the RobotModel whose batched ``terms`` and ``task_motion`` run on them. Pinocchio remains the
source of the model and the reference; every other method stays on Pinocchio.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from phantom_ctrl.errors import ModelError
from phantom_ctrl.jit import compile_level
from phantom_ctrl.model import rbd_kernels as kernels
from phantom_ctrl.model.robot import RobotModel
from phantom_ctrl.model.terms import DynamicsTerms

__all__ = ["CompiledRobotModel", "rigid_body_arrays", "verify_terms", "TERM_NAMES"]

TERM_NAMES = ("M", "Cv", "g", "J", "Jdot_v", "x", "xdot")


def _joint_axis(model: pin.Model, data: pin.Data, j: int) -> tuple[int, np.ndarray]:
    """Kind (revolute | prismatic) and local axis of tree joint j from its motion subspace."""
    S = np.reshape(pin.getJointJacobian(model, data, j, pin.ReferenceFrame.LOCAL), (6, -1))
    S = S[:, model.joints[j].idx_v]
    lin, ang = S[:3], S[3:]
    if np.linalg.norm(lin) < 1e-12 and abs(np.linalg.norm(ang) - 1.0) < 1e-12:
        return kernels.REVOLUTE, ang.copy()
    if np.linalg.norm(ang) < 1e-12 and abs(np.linalg.norm(lin) - 1.0) < 1e-12:
        return kernels.PRISMATIC, lin.copy()
    raise ModelError(f"joint {model.names[j]!r} ({model.joints[j].shortname()}) is neither a "
                     "pure revolute nor a pure prismatic joint")


def rigid_body_arrays(robot: RobotModel, tol: float = 1e-9) -> kernels.RigidBodyArrays:
    """The robot's tree as :class:`~phantom_ctrl.model.rbd_kernels.RigidBodyArrays`, verified.

    Raises:
        ModelError: On a joint the kernels do not model, or terms that differ from Pinocchio's
            by more than ``tol`` (relative to each term's largest entry).
    """
    model = robot.pin_model
    data = model.createData()
    q0 = pin.neutral(model)
    pin.computeJointJacobians(model, data, q0)
    nt = model.njoints - 1
    parent, kind = np.empty(nt, np.int64), np.empty(nt, np.int64)
    axis, R0, p0 = np.empty((nt, 3)), np.empty((nt, 3, 3)), np.empty((nt, 3))
    mass, com, inertia = np.empty(nt), np.empty((nt, 3)), np.empty((nt, 3, 3))
    for j in range(1, model.njoints):
        if model.joints[j].idx_v != j - 1:
            raise ModelError(f"joint {model.names[j]!r} is not a 1-dof joint in tree order")
        parent[j - 1] = model.parents[j] - 1
        kind[j - 1], axis[j - 1] = _joint_axis(model, data, j)
        placement, body = model.jointPlacements[j], model.inertias[j]
        R0[j - 1], p0[j - 1] = placement.rotation, placement.translation
        mass[j - 1], com[j - 1], inertia[j - 1] = body.mass, body.lever, body.inertia
    frame = model.frames[model.getFrameId(robot.ee_frame)]
    R_task, p_task = robot.task_pose
    G = np.array(robot.G, dtype=float)
    arrays = kernels.RigidBodyArrays(
        np.stack([parent, kind], axis=1),
        kernels.pack_body(axis, R0, p0, mass, com, inertia, np.array(model.armature)), G,
        kernels.pack_frame(model.gravity.linear, frame.placement.rotation,
                           frame.placement.translation, R_task, p_task),
        bool(G.shape[0] == G.shape[1] and np.array_equal(G, np.eye(nt))),
        int(frame.parentJoint) - 1)
    verify_terms(robot, lambda Q, V: _evaluate(arrays, Q, V), tol, "the compiled rigid-body terms")
    return arrays


def _evaluate(arrays: kernels.RigidBodyArrays, Q: np.ndarray, V: np.ndarray) -> DynamicsTerms:
    Q, V = np.ascontiguousarray(Q, dtype=float), np.ascontiguousarray(V, dtype=float)
    with compile_level():  # the first call compiles (or loads the cache)
        M, Cv, g, x, J, Jdv, xd = kernels.terms_batch(arrays, Q, V, kernels.workspace(arrays))
    return DynamicsTerms(M=M, Cv=Cv, g=g, J=J, Jdot_v=Jdv, x=x, xdot=xd)


def _random_states(robot: RobotModel, rng: np.random.Generator, B: int = 16):
    """States inside the joint limits (±1.2 rad where a limit is infinite) with |v| ≤ 3."""
    lo = np.where(np.isfinite(robot.q_lower), robot.q_lower, -1.2)
    hi = np.where(np.isfinite(robot.q_upper), robot.q_upper, 1.2)
    Q = rng.uniform(lo, hi, (B, robot.nv))
    return Q, rng.uniform(-3.0, 3.0, (B, robot.nv))


def verify_terms(robot: RobotModel, evaluate, tol: float, what: str) -> float:
    """Largest relative deviation of ``evaluate(Q, V)`` from Pinocchio's terms on random states.

    Raises:
        ModelError: If a term deviates by more than ``tol``.
    """
    Q, V = _random_states(robot, np.random.default_rng(1))
    ref, got = RobotModel.terms_unchecked(robot, Q, V), evaluate(Q, V)
    worst = 0.0
    for name in TERM_NAMES:
        a, b = getattr(got, name), getattr(ref, name)
        err = float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-12))
        if not err <= tol:
            raise ModelError(f"{robot.name}: {what} do not match Pinocchio ({name} differs by "
                             f"{err:.1e} relative, tolerance {tol:.0e})")
        worst = max(worst, err)
    return worst


class CompiledRobotModel(RobotModel):
    """A RobotModel whose batched ``terms`` and ``task_motion`` run on the compiled kernels.

    Args:
        robot: The Pinocchio RobotModel (e.g. from :func:`~phantom_ctrl.model.loading.load_robot`).
        tol: Largest relative deviation from Pinocchio accepted at construction.

    Raises:
        ModelError: If the tree has a joint the kernels do not model, or they disagree.
    """

    def __init__(self, robot: RobotModel, tol: float = 1e-9):
        super().__init__(robot.pin_model, robot.G, robot.ee_frame, robot.task_frame,
                         robot.name, robot.urdf_path, robot.actuated_names,
                         robot.load_warnings)
        self.arrays = rigid_body_arrays(self, tol)
        self._work = kernels.workspace(self.arrays)

    def terms_unchecked(self, Q: np.ndarray, V: np.ndarray) -> DynamicsTerms:
        """The compiled terms of a batch (see :meth:`RobotModel.terms`), read-only."""
        Q, V = np.ascontiguousarray(Q, dtype=float), np.ascontiguousarray(V, dtype=float)
        out = kernels.terms_batch(self.arrays, Q, V, self._work)
        for arr in out:
            arr.flags.writeable = False
        M, Cv, g, x, J, Jdv, xd = out
        return DynamicsTerms(M=M, Cv=Cv, g=g, J=J, Jdot_v=Jdv, x=x, xdot=xd)

    def task_motion(
        self, q: np.ndarray, v: np.ndarray, a: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """x, ẋ = J v, ẍ = J a + J̇ v in the task frame [m, m/s, m/s²], compiled."""
        n = self.nv
        Q, V, A = (np.ascontiguousarray(z, dtype=float).reshape(-1, n) for z in (q, v, a))
        with compile_level():
            x, J, Jdot_v, xdot = kernels.kinematics_batch(self.arrays, Q, V, self._work)
        return x, xdot, np.einsum("bij,bj->bi", J, A) + Jdot_v
