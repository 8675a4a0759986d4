"""Rigid-body algorithms for any tree of 1-dof joints, compiled (Numba), in actuated coordinates.

One call evaluates every term the 1 kHz loop needs — M, C·v, g, the end-effector position
Jacobian J, J̇·v, x and ẋ — for a kinematic tree of revolute and prismatic joints (fixed
joints are merged into their parent bodies by the URDF parser) with the constant coupling
``q_tree = G θ`` of :mod:`phantom_ctrl.model.coupling`. The arrays come from a Pinocchio model
(:func:`~phantom_ctrl.model.compiled_robot.rigid_body_arrays`), which stays the reference:
every term is checked against Pinocchio when the arrays are made.

Spatial algebra in world coordinates about the world origin (docs/algorithms.md, "compiled
rigid-body terms"): a spatial velocity is V = (v_O, ω) (linear part first, as Pinocchio), the
motion subspace of a revolute joint with world axis a through the point p is S = (p × a, a),
of a prismatic joint S = (a, 0); a body's spatial inertia about the origin is its mass m,
first moment h = m c and rotational inertia I_O = I_c + m(|c|² I − c cᵀ), which add up over a
subtree. Then, with no coordinate transforms between bodies,

* velocities V_i = V_λ(i) + S_i q̇_i and bias accelerations A_i = A_λ(i) + V_i × S_i q̇_i;
* C·v (RNEA without gravity): f_i = I_i A_i + V_i ×* I_i V_i, τ_i = S_iᵀ Σ_subtree f;
* g: the uniform acceleration (−g, 0) on every body gives τ_i = S_iᵀ (−m_sub g, −h_sub × g);
* M (CRBA): M_ij = S_jᵀ I_sub(i) S_i for j on the path from i to the root, plus armature;
* the end-effector point p_e: ẋ = v_O + ω × p_e and the classical acceleration
  J̇·v = A_lin + α × p_e + ω × ẋ of its joint, Jacobian columns S_lin + S_ang × p_e.

The arrays are packed into a few 2-d arrays with the column offsets below: a tuple of arrays
costs a reference count per array wherever it is passed, which at 1 kHz is not free.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from phantom_ctrl.jit import njit
from phantom_ctrl.linalg import INTERNAL

__all__ = ["RigidBodyArrays", "RbdWork", "workspace", "rbd_terms", "rbd_dynamics",
           "rbd_kinematics", "terms_batch", "kinematics_batch", "REVOLUTE", "PRISMATIC",
           "pack_body", "pack_frame", "FEW_STATES"]

REVOLUTE, PRISMATIC = 0, 1

#: topo (nt, 2) int: parent tree index (−1: the world) and kind of each joint, in Pinocchio
#: order (parent before child); body (nt, 29): local axis, joint placement in the parent
#: (R0, p0), body mass [kg], centre of mass [m] and inertia about it [kg·m²] in the joint
#: frame, armature; G (nt, n) the coupling; frame (27,): gravity [m/s²], the end-effector
#: frame's placement in its joint (R, p) and the task frame's pose in the world (R, p);
#: identity: G = I; ee_joint: the end-effector frame's joint (−1: fixed to the world).
RigidBodyArrays = namedtuple("RigidBodyArrays", "topo body G frame identity ee_joint")
#: Scratch of one evaluation: per-joint values jw (nt, 56), the tree inertia Mt (nt, nt) and
#: vectors sc (40,) — no allocation per call.
RbdWork = namedtuple("RbdWork", "jw Mt sc")

# columns of ``body``
_AX, _R0, _P0, _MASS, _COM, _IN, _ARM = 0, 3, 12, 15, 16, 19, 28
# entries of ``frame``
_GRAV, _EER, _EEP, _TR, _TP = 0, 3, 12, 15, 24
# columns of ``jw``: tree q, q̇, world R (row-major), p, S, V, A, f, composite m, h, I_O, C v, g
_Q, _V, _R, _P, _S, _VEL, _ACC, _F, _CM, _CH, _CI, _CT, _GT = (0, 1, 2, 11, 14, 20, 26, 32, 38,
                                                              39, 42, 51, 52)
_JW = 53  # then the joint's Jacobian column in task axes (3)


def pack_body(axis, R0, p0, mass, com, inertia, armature) -> np.ndarray:
    """The (nt, 29) ``body`` array from per-joint axes, placements, inertias and armature."""
    nt = len(mass)
    return np.concatenate([np.reshape(axis, (nt, 3)), np.reshape(R0, (nt, 9)),
                           np.reshape(p0, (nt, 3)), np.reshape(mass, (nt, 1)),
                           np.reshape(com, (nt, 3)), np.reshape(inertia, (nt, 9)),
                           np.reshape(armature, (nt, 1))], axis=1).astype(float)


def pack_frame(gravity, ee_R, ee_p, task_R, task_p) -> np.ndarray:
    """The (27,) ``frame`` array."""
    return np.concatenate([np.ravel(a) for a in (gravity, ee_R, ee_p, task_R, task_p)]).astype(
        float)


def workspace(ra):
    """Scratch arrays (:class:`RbdWork`) for :func:`rbd_terms` on the model ``ra`` (Python)."""
    nt = ra.topo.shape[0]
    return RbdWork(np.zeros((nt, _JW + 3)), np.zeros((nt, nt)), np.zeros(40))


@njit(cache=True, _nrt=False, **INTERNAL)
def _placements(topo, body, jw):  # pragma: no cover - compiled
    """World pose (R_i, p_i) and motion subspace S_i = (p × a, a) | (a, 0) of every joint."""
    for i in range(topo.shape[0]):
        par = topo[i, 0]
        ji, jp, bi = jw[i], jw[par], body[i]  # rows (jp is not read at the root)
        for r in range(3):  # R_i = R_λ R0, p_i = p_λ + R_λ p0
            if par < 0:
                ji[_P + r] = bi[_P0 + r]
                for c in range(3):
                    ji[_R + 3 * r + c] = bi[_R0 + 3 * r + c]
            else:
                s = jp[_P + r]
                for m in range(3):
                    s += jp[_R + 3 * r + m] * bi[_P0 + m]
                ji[_P + r] = s
                for c in range(3):
                    s = 0.0
                    for m in range(3):
                        s += jp[_R + 3 * r + m] * bi[_R0 + 3 * m + c]
                    ji[_R + 3 * r + c] = s
        ax0, ax1, ax2 = bi[_AX], bi[_AX + 1], bi[_AX + 2]
        a0 = ji[_R] * ax0 + ji[_R + 1] * ax1 + ji[_R + 2] * ax2  # world axis
        a1 = ji[_R + 3] * ax0 + ji[_R + 4] * ax1 + ji[_R + 5] * ax2
        a2 = ji[_R + 6] * ax0 + ji[_R + 7] * ax1 + ji[_R + 8] * ax2
        qi = ji[_Q]
        if topo[i, 1] == REVOLUTE:
            # R_i ← R_i Rot(axis, q) = cos q R_i + sin q [a_w]× R_i + (1 − cos q) a_w a_wᵀ R_i
            cq, sq = math.cos(qi), math.sin(qi)
            for c in range(3):
                x0, x1, x2 = ji[_R + c], ji[_R + 3 + c], ji[_R + 6 + c]
                d = (1.0 - cq) * (a0 * x0 + a1 * x1 + a2 * x2)
                ji[_R + c] = cq * x0 + sq * (a1 * x2 - a2 * x1) + d * a0
                ji[_R + 3 + c] = cq * x1 + sq * (a2 * x0 - a0 * x2) + d * a1
                ji[_R + 6 + c] = cq * x2 + sq * (a0 * x1 - a1 * x0) + d * a2
            p0, p1, p2 = ji[_P], ji[_P + 1], ji[_P + 2]
            ji[_S], ji[_S + 1], ji[_S + 2] = p1 * a2 - p2 * a1, p2 * a0 - p0 * a2, \
                p0 * a1 - p1 * a0
            ji[_S + 3], ji[_S + 4], ji[_S + 5] = a0, a1, a2
        else:
            ji[_P] += a0 * qi
            ji[_P + 1] += a1 * qi
            ji[_P + 2] += a2 * qi
            ji[_S], ji[_S + 1], ji[_S + 2] = a0, a1, a2
            ji[_S + 3], ji[_S + 4], ji[_S + 5] = 0.0, 0.0, 0.0


@njit(cache=True, _nrt=False, **INTERNAL)
def _bodies(body, jw, sc):  # pragma: no cover - compiled
    """Each body's mass, first moment h = m c and I_O = I_c + m(|c|² I − c cᵀ), world frame."""
    for i in range(body.shape[0]):
        ji, bi = jw[i], body[i]
        m = bi[_MASS]
        for r in range(3):  # c = p + R com
            s = ji[_P + r]
            for k in range(3):
                s += ji[_R + 3 * r + k] * bi[_COM + k]
            sc[r] = s
        ji[_CM] = m
        for r in range(3):
            ji[_CH + r] = m * sc[r]
        for r in range(3):  # T = R I_c into sc[3:12]
            for k in range(3):
                s = 0.0
                for j in range(3):
                    s += ji[_R + 3 * r + j] * bi[_IN + 3 * j + k]
                sc[3 + 3 * r + k] = s
        cc = sc[0] * sc[0] + sc[1] * sc[1] + sc[2] * sc[2]
        for r in range(3):
            for k in range(3):
                s = 0.0
                for j in range(3):
                    s += sc[3 + 3 * r + j] * ji[_R + 3 * k + j]
                ji[_CI + 3 * r + k] = s - m * sc[r] * sc[k] + (m * cc if r == k else 0.0)


@njit(cache=True, _nrt=False, **INTERNAL)
def _inertia_times(ji, v0, v1, v2, w0, w1, w2, out):  # pragma: no cover - compiled
    """out[0:6] = I V for a body's (m, h, I_O) in its row ji of the work array, V = (v, ω).

    I V = (m v − h × ω, h × v + I_O ω).
    """
    m = ji[_CM]
    h0, h1, h2 = ji[_CH], ji[_CH + 1], ji[_CH + 2]
    out[0] = m * v0 - (h1 * w2 - h2 * w1)
    out[1] = m * v1 - (h2 * w0 - h0 * w2)
    out[2] = m * v2 - (h0 * w1 - h1 * w0)
    c = _CI
    out[3] = (h1 * v2 - h2 * v1) + ji[c] * w0 + ji[c + 1] * w1 + ji[c + 2] * w2
    out[4] = (h2 * v0 - h0 * v2) + ji[c + 3] * w0 + ji[c + 4] * w1 + ji[c + 5] * w2
    out[5] = (h0 * v1 - h1 * v0) + ji[c + 6] * w0 + ji[c + 7] * w1 + ji[c + 8] * w2


@njit(cache=True, _nrt=False, **INTERNAL)
def _motion(topo, jw):  # pragma: no cover - compiled
    """Velocities V_i and bias accelerations A_i (q̈ = 0, no gravity) of every body."""
    for i in range(topo.shape[0]):
        par = topo[i, 0]
        ji, jp = jw[i], jw[par]  # (jp is not read at the root)
        qd = ji[_V]
        for r in range(6):
            ji[_VEL + r] = (jp[_VEL + r] if par >= 0 else 0.0) + ji[_S + r] * qd
            ji[_ACC + r] = jp[_ACC + r] if par >= 0 else 0.0
        v0, v1, v2 = ji[_VEL], ji[_VEL + 1], ji[_VEL + 2]
        w0, w1, w2 = ji[_VEL + 3], ji[_VEL + 4], ji[_VEL + 5]
        s0, s1, s2 = ji[_S], ji[_S + 1], ji[_S + 2]
        s3, s4, s5 = ji[_S + 3], ji[_S + 4], ji[_S + 5]
        # A_i += V_i ×m S_i q̇_i with V ×m W = (ω × w_v + v × w_ω, ω × w_ω)
        ji[_ACC] += qd * ((w1 * s2 - w2 * s1) + (v1 * s5 - v2 * s4))
        ji[_ACC + 1] += qd * ((w2 * s0 - w0 * s2) + (v2 * s3 - v0 * s5))
        ji[_ACC + 2] += qd * ((w0 * s1 - w1 * s0) + (v0 * s4 - v1 * s3))
        ji[_ACC + 3] += qd * (w1 * s5 - w2 * s4)
        ji[_ACC + 4] += qd * (w2 * s3 - w0 * s5)
        ji[_ACC + 5] += qd * (w0 * s4 - w1 * s3)


@njit(cache=True, _nrt=False, **INTERNAL)
def _bias(topo, jw, sc):  # pragma: no cover - compiled
    """C v of the tree (ct) from the velocities and bias accelerations of :func:`_motion`."""
    nt = topo.shape[0]
    for i in range(nt):
        ji = jw[i]
        v0, v1, v2 = ji[_VEL], ji[_VEL + 1], ji[_VEL + 2]
        w0, w1, w2 = ji[_VEL + 3], ji[_VEL + 4], ji[_VEL + 5]
        # f_i = I A_i + V_i ×f (I V_i), V ×f F = (ω × F_v, v × F_v + ω × F_ω); h = I V in sc
        _inertia_times(ji, ji[_ACC], ji[_ACC + 1], ji[_ACC + 2], ji[_ACC + 3],
                       ji[_ACC + 4], ji[_ACC + 5], sc[12:18])
        _inertia_times(ji, v0, v1, v2, w0, w1, w2, sc[18:24])
        g0, g1, g2, g3, g4, g5 = sc[18], sc[19], sc[20], sc[21], sc[22], sc[23]
        ji[_F] = sc[12] + (w1 * g2 - w2 * g1)
        ji[_F + 1] = sc[13] + (w2 * g0 - w0 * g2)
        ji[_F + 2] = sc[14] + (w0 * g1 - w1 * g0)
        ji[_F + 3] = sc[15] + (v1 * g2 - v2 * g1) + (w1 * g5 - w2 * g4)
        ji[_F + 4] = sc[16] + (v2 * g0 - v0 * g2) + (w2 * g3 - w0 * g5)
        ji[_F + 5] = sc[17] + (v0 * g1 - v1 * g0) + (w0 * g4 - w1 * g3)
    for i in range(nt - 1, -1, -1):
        ji = jw[i]
        s = 0.0
        for r in range(6):
            s += ji[_S + r] * ji[_F + r]
        ji[_CT] = s
        par = topo[i, 0]
        if par >= 0:
            jp = jw[par]
            for r in range(6):
                jp[_F + r] += ji[_F + r]


@njit(cache=True, _nrt=False, **INTERNAL)
def _composite(topo, body, frame, jw, Mt, sc):  # pragma: no cover - compiled
    """M of the tree (CRBA) and its gravity torque g from the subtree inertias (in place)."""
    nt = topo.shape[0]
    gv0, gv1, gv2 = frame[_GRAV], frame[_GRAV + 1], frame[_GRAV + 2]
    for i in range(nt):
        for j in range(nt):
            Mt[i, j] = 0.0  # joints on different branches do not couple
    for i in range(nt - 1, -1, -1):  # the subtree sums (children come after parents)
        par = topo[i, 0]
        if par >= 0:
            ji, jp = jw[i], jw[par]
            for r in range(_CM, _CT):
                jp[r] += ji[r]
    for i in range(nt):
        ji = jw[i]
        m, h0, h1, h2 = ji[_CM], ji[_CH], ji[_CH + 1], ji[_CH + 2]
        s0, s1, s2 = ji[_S], ji[_S + 1], ji[_S + 2]
        s3, s4, s5 = ji[_S + 3], ji[_S + 4], ji[_S + 5]
        # gravity: τ_i = S_iᵀ (−m g, −h × g), with g the gravity acceleration (0, 0, −9.81)
        ji[_GT] = -(s0 * m * gv0 + s1 * m * gv1 + s2 * m * gv2
                    + s3 * (h1 * gv2 - h2 * gv1) + s4 * (h2 * gv0 - h0 * gv2)
                    + s5 * (h0 * gv1 - h1 * gv0))
        _inertia_times(ji, s0, s1, s2, s3, s4, s5, sc[12:18])
        Mt[i, i] = (s0 * sc[12] + s1 * sc[13] + s2 * sc[14] + s3 * sc[15] + s4 * sc[16]
                    + s5 * sc[17]) + body[i, _ARM]
        j = topo[i, 0]
        while j >= 0:
            jj = jw[j]
            v = 0.0
            for r in range(6):
                v += jj[_S + r] * sc[12 + r]
            Mt[i, j] = Mt[j, i] = v
            j = topo[j, 0]


@njit(cache=True, _nrt=False, **INTERNAL)
def _to_tree(G, identity, q, v, jw):  # pragma: no cover - compiled
    """q_tree = G θ and v_tree = G θ̇ into the work array."""
    nt, n = G.shape
    for i in range(nt):
        if identity:
            jw[i, _Q], jw[i, _V] = q[i], v[i]
            continue
        sq, sv = 0.0, 0.0
        for c in range(n):
            sq += G[i, c] * q[c]
            sv += G[i, c] * v[c]
        jw[i, _Q], jw[i, _V] = sq, sv


@njit(cache=True, _nrt=False)
def rbd_dynamics(ra, q, v, M, Cv, g, w):  # pragma: no cover - compiled
    """M(θ) [kg·m²], C(θ, θ̇)θ̇ and g(θ) [N·m] in actuated coordinates; w: :func:`workspace`."""
    topo, body, G, frame, identity = ra.topo, ra.body, ra.G, ra.frame, ra.identity
    jw, Mt, sc = w.jw, w.Mt, w.sc
    nt, n = G.shape
    _to_tree(G, identity, q, v, jw)
    _placements(topo, body, jw)
    _bodies(body, jw, sc)
    _motion(topo, jw)
    _bias(topo, jw, sc)
    _composite(topo, body, frame, jw, Mt, sc)
    if identity:
        for i in range(n):
            Cv[i], g[i] = jw[i, _CT], jw[i, _GT]
            for j in range(n):
                M[i, j] = Mt[i, j]
        return
    for a in range(n):  # M = Gᵀ M_tree G, C v = Gᵀ (C v)_tree, g = Gᵀ g_tree
        sc_, sg = 0.0, 0.0
        for i in range(nt):
            sc_ += G[i, a] * jw[i, _CT]
            sg += G[i, a] * jw[i, _GT]
        Cv[a], g[a] = sc_, sg
        for b in range(n):
            s = 0.0
            for i in range(nt):
                gi = G[i, a]
                if gi != 0.0:
                    for k in range(nt):
                        s += gi * Mt[i, k] * G[k, b]
            M[a, b] = s


@njit(cache=True, _nrt=False, inline="always")
def rbd_terms(ra, q, v, out, w):  # pragma: no cover - compiled
    """Every term at (θ, θ̇): :func:`rbd_dynamics` and the end-effector kinematics.

    Into ``out`` = (M, C q̇, g, x, J, J̇·v, ẋ), a 7-tuple or the loop's terms record in that
    order. The end-effector position x [m], position Jacobian J (3, n) [m/rad], J̇·v [m/s²] and
    ẋ [m/s] are in the task frame.
    """
    M, Cv, g, x, J, Jdv, xd = out
    rbd_dynamics(ra, q, v, M, Cv, g, w)
    _end_effector(ra, x, J, Jdv, xd, w)


@njit(cache=True, _nrt=False, **INTERNAL)
def rbd_kinematics(ra, q, v, x, J, Jdv, xd, w):  # pragma: no cover - compiled
    """The end-effector kinematics of :func:`rbd_terms` alone (no dynamics)."""
    _to_tree(ra.G, ra.identity, q, v, w.jw)
    _placements(ra.topo, ra.body, w.jw)
    _motion(ra.topo, w.jw)
    _end_effector(ra, x, J, Jdv, xd, w)


@njit(cache=True, _nrt=False)
def _end_effector(ra, x, J, Jdv, xd, w):  # pragma: no cover - compiled
    """x, J, J̇ v and ẋ of the end-effector point from the placements and motion of the tree."""
    topo, G, f, identity, je = ra.topo, ra.G, ra.frame, ra.identity, ra.ee_joint
    jw, sc = w.jw, w.sc
    nt, n = G.shape
    pe, ve, ae = sc[24:27], sc[27:30], sc[30:33]
    if je < 0:
        for r in range(3):
            pe[r], ve[r], ae[r] = f[_EEP + r], 0.0, 0.0
    else:
        jr = jw[je]
        for r in range(3):
            s = jr[_P + r]
            for k in range(3):
                s += jr[_R + 3 * r + k] * f[_EEP + k]
            pe[r] = s
        om0, om1, om2 = jr[_VEL + 3], jr[_VEL + 4], jr[_VEL + 5]
        al0, al1, al2 = jr[_ACC + 3], jr[_ACC + 4], jr[_ACC + 5]
        ve[0] = jr[_VEL] + om1 * pe[2] - om2 * pe[1]
        ve[1] = jr[_VEL + 1] + om2 * pe[0] - om0 * pe[2]
        ve[2] = jr[_VEL + 2] + om0 * pe[1] - om1 * pe[0]
        ae[0] = jr[_ACC] + (al1 * pe[2] - al2 * pe[1]) + (om1 * ve[2] - om2 * ve[1])
        ae[1] = jr[_ACC + 1] + (al2 * pe[0] - al0 * pe[2]) + (om2 * ve[0] - om0 * ve[2])
        ae[2] = jr[_ACC + 2] + (al0 * pe[1] - al1 * pe[0]) + (om0 * ve[1] - om1 * ve[0])
    for i in range(nt):  # world-axis columns S_lin + S_ang × p_e on the path to the root
        jw[i, _JW], jw[i, _JW + 1], jw[i, _JW + 2] = 0.0, 0.0, 0.0
    k = je
    while k >= 0:
        jk = jw[k]
        s0, s1, s2 = jk[_S], jk[_S + 1], jk[_S + 2]
        s3, s4, s5 = jk[_S + 3], jk[_S + 4], jk[_S + 5]
        j0 = s0 + s4 * pe[2] - s5 * pe[1]
        j1 = s1 + s5 * pe[0] - s3 * pe[2]
        j2 = s2 + s3 * pe[1] - s4 * pe[0]
        for r in range(3):  # task axes: R_taskᵀ (·)
            jk[_JW + r] = f[_TR + r] * j0 + f[_TR + 3 + r] * j1 + f[_TR + 6 + r] * j2
        k = topo[k, 0]
    for r in range(3):
        x[r] = (f[_TR + r] * (pe[0] - f[_TP]) + f[_TR + 3 + r] * (pe[1] - f[_TP + 1])
                + f[_TR + 6 + r] * (pe[2] - f[_TP + 2]))
        xd[r] = f[_TR + r] * ve[0] + f[_TR + 3 + r] * ve[1] + f[_TR + 6 + r] * ve[2]
        Jdv[r] = f[_TR + r] * ae[0] + f[_TR + 3 + r] * ae[1] + f[_TR + 6 + r] * ae[2]
        for c in range(n):
            if identity:
                J[r, c] = jw[c, _JW + r]
                continue
            s = 0.0
            for i in range(nt):
                s += jw[i, _JW + r] * G[i, c]
            J[r, c] = s


def kinematics_batch(ra, Q, V, w):
    """:func:`rbd_kinematics` for a batch (B, n) of states: fresh (x, J, Jdot_v, xdot).

    The outputs are allocated here, in Python: a compiled allocation costs the first
    compilation its allocator's own compilation.
    """
    B, n = Q.shape
    out = (np.empty((B, 3)), np.empty((B, 3, n)), np.empty((B, 3)), np.empty((B, 3)))
    _kinematics_into(ra, Q, V, w, *out)
    return out


@njit(cache=True, _nrt=False, nogil=True)
def _kinematics_into(ra, Q, V, w, x, J, Jdv, xd):  # pragma: no cover - compiled
    """:func:`rbd_kinematics` of each state into the given outputs."""
    for b in range(Q.shape[0]):
        rbd_kinematics(ra, Q[b], V[b], x[b], J[b], Jdv[b], xd[b], w)


#: Up to this many states, :func:`terms_batch` calls the loop's own compiled steps from Python
#: state by state (the checks before the first period, a run's initial states), so that a
#: first compiled run compiles no batch kernel of its own; larger batches use the kernel.
FEW_STATES = 16


def terms_batch(ra, Q, V, w):
    """:func:`rbd_terms` for a batch (B, n) of states: fresh (M, Cv, g, x, J, Jdot_v, xdot).

    The same compiled steps either way (:data:`FEW_STATES`), so the same values.
    """
    B, n = Q.shape
    out = (np.empty((B, n, n)), np.empty((B, n)), np.empty((B, n)), np.empty((B, 3)),
           np.empty((B, 3, n)), np.empty((B, 3)), np.empty((B, 3)))
    if B > FEW_STATES:
        _terms_into(ra, Q, V, w, out)
        return out
    M, Cv, g, x, J, Jdv, xd = out
    for b in range(B):  # (rbd_terms, its two steps called here)
        rbd_dynamics(ra, Q[b], V[b], M[b], Cv[b], g[b], w)
        _end_effector(ra, x[b], J[b], Jdv[b], xd[b], w)
    return out


@njit(cache=True, _nrt=False)
def _terms_into(ra, Q, V, w, out):  # pragma: no cover - compiled
    """:func:`rbd_terms` of each state into the outputs (seven arrays with a run axis)."""
    M, Cv, g, x, J, Jdv, xd = out
    for b in range(Q.shape[0]):
        rbd_terms(ra, Q[b], V[b], (M[b], Cv[b], g[b], x[b], J[b], Jdv[b], xd[b]), w)
