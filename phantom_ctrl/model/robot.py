"""RobotModel: rigid-body dynamics over Pinocchio, in actuated coordinates.

The model works in the n actuated coordinates θ. Pinocchio's tree coordinates are
``q_tree = G θ`` with a constant coupling matrix G (identity for a serial robot), so

    M = Gᵀ M_tree G,   g = Gᵀ g_tree,   C(θ, θ̇) θ̇ = Gᵀ nle_tree(Gθ, Gθ̇) − g,
    C = Gᵀ C_tree G,   J = J_tree G,

exactly, because G is constant (no Ġ term). Task-space quantities (fk, J, J̇) refer to the
end-effector frame origin and are expressed in a task frame fixed to the world.

Every method accepts one configuration, shape (n,), and returns unbatched arrays, or a batch,
shape (B, n), and returns arrays with a leading B axis. A RobotModel holds one Pinocchio
``Data`` workspace: it is not thread-safe; use one instance per thread.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from phantom_ctrl.errors import FrameNotFound, ModelError, ShapeError
from phantom_ctrl.model.coupling import CoordinateMap, movable_joint_names
from phantom_ctrl.model.terms import DynamicsTerms, as_batch, readonly
from phantom_ctrl.model.variants import add_point_mass, scale_inertias

__all__ = ["RobotModel"]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def _sym(M: np.ndarray) -> np.ndarray:
    """Symmetric matrix (stack) from the upper triangle (crba may fill only that)."""
    return np.triu(M) + np.swapaxes(np.triu(M, 1), -1, -2)


class RobotModel:
    """Rigid-body dynamics of a robot in actuated coordinates θ.

    Args:
        pin_model: Pinocchio tree model (copied). Only 1-dof joints (revolute, prismatic,
            continuous) are supported.
        G: Coupling matrix, shape (nv_tree, n), full column rank; ``q_tree = G θ``.
        ee_frame: Name of the end-effector frame.
        task_frame: Name of a frame fixed to the world in which task-space quantities are
            expressed, or None for the world frame.
        name: Human-readable robot name.
        urdf_path: Source URDF (for visualisation), if any.
        actuated_names: Names of the actuated coordinates; default: the tree joint names if G
            is the identity, else ``q1..qn``.
        load_warnings: What loading found doubtful (e.g. an inconsistent CAD inertia), one
            line each; kept as :attr:`load_warnings` for the tools to print.

    Raises:
        ModelError: On unsupported joints, a bad coupling matrix or a moving task frame.
        FrameNotFound: If ``ee_frame`` or ``task_frame`` does not exist.
    """

    def __init__(
        self,
        pin_model: pin.Model,
        G: np.ndarray,
        ee_frame: str,
        task_frame: str | None = None,
        name: str = "robot",
        urdf_path: str | None = None,
        actuated_names: Sequence[str] | None = None,
        load_warnings: Sequence[str] = (),
    ):
        self._model = pin.Model(pin_model)
        self._data = self._model.createData()
        self._map = CoordinateMap(self._model, G)
        n = self.nv
        if actuated_names is None:
            joints = movable_joint_names(self._model)
            actuated_names = joints if self._map.identity else [f"q{i + 1}" for i in range(n)]
        if len(actuated_names) != n:
            raise ModelError(f"{len(actuated_names)} actuated names given for {n} coordinates")
        self.actuated_names: tuple[str, ...] = tuple(actuated_names)
        self.load_warnings: tuple[str, ...] = tuple(load_warnings)
        self.name = name
        self.urdf_path = None if urdf_path is None else str(urdf_path)
        self.ee_frame = ee_frame
        self.task_frame = task_frame
        self._ee_id = self._frame_id(ee_frame)
        self._set_task_frame(task_frame)
        limits = self._map.actuated_limits(self._model)
        self.q_lower, self.q_upper, self.v_max, self.effort_limit = limits
        self._fill_lower = self._check_symmetric_fill()

    def _frame_id(self, frame: str) -> int:
        if not isinstance(frame, str) or not self._model.existFrame(frame):
            raise FrameNotFound(str(frame), self.frame_names())
        return int(self._model.getFrameId(frame))

    def _set_task_frame(self, task_frame: str | None) -> None:
        self._R_task, self._p_task = np.eye(3), np.zeros(3)
        self._world_task = task_frame is None
        if task_frame is None:
            return
        fid = self._frame_id(task_frame)
        if self._model.frames[fid].parentJoint != 0:
            raise ModelError(f"task frame {task_frame!r} must be fixed to the world")
        pin.framesForwardKinematics(self._model, self._data, pin.neutral(self._model))
        placement = self._data.oMf[fid]
        self._R_task, self._p_task = placement.rotation.copy(), placement.translation.copy()
        self._world_task = np.array_equal(self._R_task, np.eye(3)) and not self._p_task.any()

    # ------------------------------------------------------------------------ properties
    @property
    def nv(self) -> int:
        """Number of actuated coordinates n."""
        return int(self._map.G.shape[1])

    @property
    def G(self) -> np.ndarray:
        """Coupling matrix, shape (nv_tree, n), read-only."""
        return self._map.G

    @property
    def task_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Pose of the task frame in the world: read-only copies (R (3, 3), p (3,) [m]).

        A task-frame point x maps to the world as ``R @ x + p``.
        """
        return readonly(self._R_task.copy()), readonly(self._p_task.copy())

    @property
    def pin_model(self) -> pin.Model:
        """The underlying Pinocchio tree model (treat as read-only)."""
        return self._model

    @property
    def body_names(self) -> tuple[str, ...]:
        """Bodies, one per tree joint in Pinocchio order (the order of ``with_scaled_inertias``)."""
        m = self._model
        names = []
        for j in range(1, m.njoints):
            bodies = [f.name for f in m.frames if f.parentJoint == j and f.type == pin.BODY]
            names.append(bodies[0] if bodies else m.names[j])
        return tuple(names)

    def frame_names(self) -> tuple[str, ...]:
        """Names of all frames of the model, in Pinocchio order."""
        return tuple(f.name for f in self._model.frames)

    # ------------------------------------------------------------------ batching helpers
    def _batch(self, a: np.ndarray, name: str) -> tuple[np.ndarray, bool]:
        """Validated (B, n) float view of ``a`` and whether it was a single (n,) input."""
        if np.iscomplexobj(a):
            as_batch(a, self.nv, name)  # raises: a complex state is refused, not truncated
        arr = np.asarray(a, dtype=float)
        single = arr.ndim == 1
        if single:
            arr = arr[None, :]
        if arr.ndim != 2 or arr.shape[1] != self.nv or not np.isfinite(arr).all():
            as_batch(a, self.nv, name)  # raises the descriptive ShapeError
        return arr, single

    def _pair(self, q: np.ndarray, v: np.ndarray, vname: str = "v"):
        Q, single = self._batch(q, "q")
        V, _ = self._batch(v, vname)
        if Q.shape != V.shape or np.ndim(q) != np.ndim(v):
            raise ShapeError(f"{vname} must have the shape of q {np.shape(q)}, got {np.shape(v)}")
        return Q, V, single

    def _stack(self, fn, shape: tuple[int, ...], *arrays: np.ndarray) -> np.ndarray:
        out = np.empty((arrays[0].shape[0], *shape))
        for b, args in enumerate(zip(*arrays, strict=True)):
            out[b] = fn(*args)
        return out

    @staticmethod
    def _out(a: np.ndarray, single: bool) -> np.ndarray:
        return a[0] if single else a

    # ------------------------------------------------------------------------- dynamics
    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """Joint-space inertia matrix M(q) [kg·m²], shape (n, n) or (B, n, n)."""
        Q, single = self._batch(q, "q")
        m, d, nt = self._model, self._data, self._model.nv
        Mt = self._stack(lambda qc: pin.crba(m, d, qc), (nt, nt), self._map.config(Q))
        return self._out(self._map.mat(_sym(Mt)), single)

    def coriolis_matrix(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Christoffel-consistent Coriolis matrix C(q, v) [N·m·s/rad] (Ṁ − 2C skew)."""
        Q, V, single = self._pair(q, v)
        m, d, nt = self._model, self._data, self._model.nv
        fn = lambda qc, vt: pin.computeCoriolisMatrix(m, d, qc, vt)  # noqa: E731
        Ct = self._stack(fn, (nt, nt), self._map.config(Q), self._map.tree(V))
        return self._out(self._map.mat(Ct), single)

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """Gravity torque g(q) [N·m], shape (n,) or (B, n)."""
        Q, single = self._batch(q, "q")
        m, d = self._model, self._data
        fn = lambda qc: pin.computeGeneralizedGravity(m, d, qc)  # noqa: E731
        gt = self._stack(fn, (m.nv,), self._map.config(Q))
        return self._out(self._map.vec(gt), single)

    def nonlinear_effects(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """C(q, v) v + g(q) [N·m], shape (n,) or (B, n)."""
        Q, V, single = self._pair(q, v)
        m, d = self._model, self._data
        fn = lambda qc, vt: pin.nonLinearEffects(m, d, qc, vt)  # noqa: E731
        nle = self._stack(fn, (m.nv,), self._map.config(Q), self._map.tree(V))
        return self._out(self._map.vec(nle), single)

    def forward_dynamics(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Joint acceleration solving M a = τ − C v − g (Cholesky) [rad/s²].

        Raises:
            ModelError: If M is not positive definite at some configuration.
        """
        Q, V, single = self._pair(q, v)
        T, _ = self._batch(tau, "tau")
        if T.shape != Q.shape:
            raise ShapeError(f"tau must have the shape of q {np.shape(q)}, got {np.shape(tau)}")
        try:
            L = np.linalg.cholesky(self.mass_matrix(Q))
        except np.linalg.LinAlgError:
            raise ModelError("mass matrix is not positive definite") from None
        rhs = (T - self.nonlinear_effects(Q, V))[..., None]
        a = np.linalg.solve(np.swapaxes(L, -1, -2), np.linalg.solve(L, rhs))[..., 0]
        return self._out(a, single)

    def inverse_dynamics(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Joint torque τ = M a + C v + g [N·m] (RNEA), shape (n,) or (B, n)."""
        Q, V, single = self._pair(q, v)
        A, _ = self._batch(a, "a")
        if A.shape != Q.shape:
            raise ShapeError(f"a must have the shape of q {np.shape(q)}, got {np.shape(a)}")
        m, d = self._model, self._data
        fn = lambda qc, vt, at: pin.rnea(m, d, qc, vt, at)  # noqa: E731
        tau = self._stack(fn, (m.nv,), self._map.config(Q), self._map.tree(V), self._map.tree(A))
        return self._out(self._map.vec(tau), single)

    # ------------------------------------------------------------------------ kinematics
    def _task_vec(self, X: np.ndarray) -> np.ndarray:
        """World-axis vectors (B, 3) expressed in task-frame axes."""
        return X if self._world_task else X @ self._R_task

    def _task_jac(self, Jt: np.ndarray) -> np.ndarray:
        """World-axis tree Jacobians (B, 3k, nv_tree) → task-axis actuated Jacobians."""
        if not self._world_task:
            B, rows, nt = Jt.shape
            if rows == 3:
                Jt = self._R_task.T @ Jt
            else:
                Jt = (self._R_task.T @ Jt.reshape(B, rows // 3, 3, nt)).reshape(B, rows, nt)
        return Jt if self._map.identity else Jt @ self._map.G

    def fk(self, q: np.ndarray) -> np.ndarray:
        """End-effector position in the task frame [m], shape (3,) or (B, 3)."""
        Q, single = self._batch(q, "q")
        m, d, fid = self._model, self._data, self._ee_id

        def pos(qc: np.ndarray) -> np.ndarray:
            pin.forwardKinematics(m, d, qc)
            return pin.updateFramePlacement(m, d, fid).translation

        x = self._stack(pos, (3,), self._map.config(Q))
        return self._out(self._task_vec(x - self._p_task), single)

    def jacobian(self, q: np.ndarray, full: bool = False) -> np.ndarray:
        """End-effector Jacobian in task-frame axes [m/rad].

        Args:
            q: Joint positions, shape (n,) or (B, n) [rad].
            full: If True return the 6×n Jacobian (linear rows, then angular [rad/s per rad/s]).

        Returns:
            Shape (3, n) (or (6, n) if ``full``), with a leading B axis for batched input.
        """
        Q, single = self._batch(q, "q")
        m, d, fid = self._model, self._data, self._ee_id
        rows = 6 if full else 3
        fn = lambda qc: pin.computeFrameJacobian(m, d, qc, fid, _LWA)[:rows]  # noqa: E731
        Jt = self._stack(fn, (rows, m.nv), self._map.config(Q))
        return self._out(self._task_jac(Jt), single)

    def frame_jacobian(self, q: np.ndarray, frame: str) -> np.ndarray:
        """Position Jacobian of the origin of any frame, in task-frame axes [m/rad].

        A force F at that frame's origin (task axes) acts on the joints as τ = Jᵀ F.

        Args:
            q: Joint positions, shape (n,) or (B, n) [rad].
            frame: Frame name (any of :meth:`frame_names`).

        Returns:
            Shape (3, n), with a leading B axis for batched input.

        Raises:
            FrameNotFound: If the frame does not exist.
        """
        fid = self._frame_id(frame)
        Q, single = self._batch(q, "q")
        m, d = self._model, self._data
        fn = lambda qc: pin.computeFrameJacobian(m, d, qc, fid, _LWA)[:3]  # noqa: E731
        Jt = self._stack(fn, (3, m.nv), self._map.config(Q))
        return self._out(self._task_jac(Jt), single)

    def jacobian_dot(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Time derivative J̇(q, v) of the position Jacobian in the task frame [m/(rad·s)]."""
        Q, V, single = self._pair(q, v)
        m, d, fid = self._model, self._data, self._ee_id

        def jdot(qc: np.ndarray, vt: np.ndarray) -> np.ndarray:
            pin.computeJointJacobiansTimeVariation(m, d, qc, vt)
            pin.updateFramePlacement(m, d, fid)
            return pin.getFrameJacobianTimeVariation(m, d, fid, _LWA)[:3]

        Jd = self._stack(jdot, (3, m.nv), self._map.config(Q), self._map.tree(V))
        return self._out(self._task_jac(Jd), single)

    def task_motion(
        self, q: np.ndarray, v: np.ndarray, a: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """End-effector position, velocity and acceleration in the task frame for (B, n) states.

        x = fk(q), ẋ = J v, ẍ = J a + J̇ v (one forward-kinematics pass per state): how the
        engine maps a joint-space reference to task space [m, m/s, m/s²].
        """
        Q, V, _ = self._pair(q, v)
        A, _ = self._batch(a, "a")
        Qc, Vt, At = self._map.config(Q), self._map.tree(V), self._map.tree(A)
        m, d, fid = self._model, self._data, self._ee_id
        out = np.empty((Q.shape[0], 3, 3))
        for b in range(Q.shape[0]):
            pin.forwardKinematics(m, d, Qc[b], Vt[b], At[b])
            out[b, 0] = pin.updateFramePlacement(m, d, fid).translation
            out[b, 1] = pin.getFrameVelocity(m, d, fid, _LWA).linear
            out[b, 2] = pin.getFrameClassicalAcceleration(m, d, fid, _LWA).linear
        out[:, 0] -= self._p_task
        if not self._world_task:
            out = out @ self._R_task
        return out[:, 0], out[:, 1], out[:, 2]

    # ------------------------------------------------------------------------- hot path
    def _check_symmetric_fill(self) -> bool:
        """Whether computeAllTerms leaves the lower triangle of M empty (version dependent)."""
        rng = np.random.default_rng(0)
        qc = self._map.config(rng.uniform(-1.0, 1.0, (1, self.nv)))[0]
        pin.computeAllTerms(self._model, self._data, qc, np.zeros(self._model.nv))
        M = self._data.M
        return not np.allclose(M, M.T, rtol=0.0, atol=1e-15 * max(1.0, np.abs(M).max()))

    def terms(self, q: np.ndarray, v: np.ndarray, coriolis_matrix: bool = False) -> DynamicsTerms:
        """All dynamics and kinematics terms of a batch of states, in one pass per state.

        One ``computeAllTerms`` per state gives M, nle, g, the joint Jacobians and the
        zero-acceleration kinematics; the ee Jacobian and classical acceleration are read
        from it. This is the simulator's hot path.

        Args:
            q: Joint positions, shape (B, n) or (n,) (then B = 1) [rad].
            v: Joint velocities, same shape as ``q`` [rad/s].
            coriolis_matrix: Also compute the Coriolis matrix C (one extra pass).

        Returns:
            Read-only copies: M, Cv, g, J, Jdot_v (= J̇ v), x, xdot (task frame) and C.
        """
        Q, V, _ = self._pair(q, v)
        out = self.terms_unchecked(Q, V)
        if not coriolis_matrix:
            return out
        C = readonly(self.coriolis_matrix(Q, V))
        return DynamicsTerms(out.M, out.Cv, out.g, out.J, out.Jdot_v, out.x, out.xdot, C)

    def terms_unchecked(self, Q: np.ndarray, V: np.ndarray) -> DynamicsTerms:
        """:meth:`terms` without input validation, for callers that own their arrays.

        The simulation engine calls this with states it produced and checked itself.

        Args:
            Q: Finite float64 joint positions, shape (B, n) [rad].
            V: Finite float64 joint velocities, shape (B, n) [rad/s].

        Returns:
            As :meth:`terms` (C is None); the arrays are fresh and read-only.
        """
        Qc, Vt = self._map.config(Q), self._map.tree(V)
        B, nt = Q.shape[0], self._model.nv
        m, d, fid = self._model, self._data, self._ee_id
        cat, place = pin.computeAllTerms, pin.updateFramePlacement
        acc, jac = pin.getFrameClassicalAcceleration, pin.getFrameJacobian
        Mt, Jt = np.empty((B, nt, nt)), np.empty((B, 3, nt))
        kin, dyn = np.empty((B, 2, 3)), np.empty((B, 2, nt))  # [x, a_ee], [nle, g]
        for b in range(B):
            cat(m, d, Qc[b], Vt[b])
            Mt[b] = d.M
            dyn[b, 0] = d.nle
            dyn[b, 1] = d.g
            kin[b, 0] = place(m, d, fid).translation
            kin[b, 1] = acc(m, d, fid, _LWA).linear
            Jt[b] = jac(m, d, fid, _LWA)[:3]
        if self._fill_lower:
            Mt = _sym(Mt)
        if not self._world_task:
            kin[:, 0] -= self._p_task
            kin = kin @ self._R_task
        dyn = self._map.vec(dyn)
        J = self._task_jac(Jt)
        xdot = (J @ V[:, :, None])[:, :, 0]
        M = self._map.mat(Mt)
        Cv = dyn[:, 0] - dyn[:, 1]
        g, Jdot_v, x = dyn[:, 1], kin[:, 1], kin[:, 0]
        for arr in (M, Cv, g, J, Jdot_v, x, xdot):
            arr.flags.writeable = False
        return DynamicsTerms(M=M, Cv=Cv, g=g, J=J, Jdot_v=Jdot_v, x=x, xdot=xdot)

    # ------------------------------------------------------------------ model variants
    def _with_model(self, model: pin.Model) -> RobotModel:
        return RobotModel(
            model,
            self._map.G,
            self.ee_frame,
            self.task_frame,
            self.name,
            self.urdf_path,
            self.actuated_names,
            self.load_warnings,
        )

    def with_point_mass(
        self, mass: float, frame: str | None = None, offset: Sequence[float] = (0.0, 0.0, 0.0)
    ) -> RobotModel:
        """Copy with a point mass [kg] at a frame (default the ee frame) + offset [m].

        See :func:`phantom_ctrl.model.variants.add_point_mass`; this model is unchanged.
        """
        fid = self._frame_id(self.ee_frame if frame is None else frame)
        return self._with_model(add_point_mass(self._model, fid, mass, offset))

    def with_scaled_inertias(self, factors: Sequence[float] | np.ndarray) -> RobotModel:
        """Copy with each body's mass and inertia scaled, one factor per :attr:`body_names`.

        See :func:`phantom_ctrl.model.variants.scale_inertias`; armature is not scaled.
        """
        return self._with_model(scale_inertias(self._model, factors))

    def __repr__(self) -> str:
        return f"RobotModel({self.name!r}, n={self.nv}, ee={self.ee_frame!r})"
