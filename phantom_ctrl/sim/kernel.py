"""The compiled 1 kHz loop: the control period of :mod:`phantom_ctrl.sim.engine` in Numba.

The same period as the NumPy engine (DESIGN §3), for the component set that
:mod:`phantom_ctrl.sim.compiled` can lower to plain arrays: the Phantom closed form
(:mod:`phantom_ctrl.model.phantom_kernels`) as plant and estimate model, Stribeck friction,
the impedance (Eq. 3) or PD-gravity (Eq. 4) law, the observers NDOB (Eq. 7), GMO, ESO and DKF
(:mod:`phantom_ctrl.sim.kernel_observers`), compensation with one of their estimates,
saturation, time-only task forces and joint torques (precomputed per substep), virtual
fixtures (half-space, box) and the 100 Hz log with its ground truth.

Runs are independent, so each run advances through the periods [k0, k1) in turn; a run that
diverges stops and leaves its code in ``status[b] = (code, period, joint)`` (codes below).
The arguments are the namedtuples of :mod:`phantom_ctrl.sim.compiled` and
:mod:`phantom_ctrl.sim.lowering` and the state arrays,
which are updated in place so that a horizon can be run in chunks (for the progress bar).
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

from phantom_ctrl.model.phantom_kernels import dynamics, kinematics
from phantom_ctrl.sim.kernel_linalg import matvec3, solve3, tmatvec3
from phantom_ctrl.sim.kernel_observers import observe

__all__ = ["run_periods", "SIGNALS", "OK", "NON_FINITE", "PAST_LIMIT", "TORQUE_NON_FINITE"]

#: The logged signals, in the order of the first axis of the log buffer (then tau_hat).
SIGNALS = ("q", "v", "tau_cmd", "tau_ext", "tau_int", "tau_dist",
           "x", "xdot", "x_des", "F_ext", "F_contact")
OK, NON_FINITE, PAST_LIMIT, TORQUE_NON_FINITE = 0, 1, 2, 3
_HAT = len(SIGNALS)
# Scratch reused by every period (no allocation in the loop): vectors v[0..19], a 3 × 3 matrix,
# the (3, 4) elimination array of the solve, six 6 × 6 matrices for the DKF, the observers'
# rows o, the network's inputs xs and hidden units h, the nominal M (nm) with C v, g, Ŝ q̇, ĝ
# and the estimate robot's C v, g (nv), the estimate robot's M (em) and the payload rows (pay).
# Each helper owns fixed rows of v (plant rows 10–19).
Workspace = namedtuple("Workspace", "v m lu m6 o xs h nm nv em pay")


@njit(cache=True)
def _row(arr, k, b):  # pragma: no cover - compiled
    """Row (k, b) of a (K | 1, B | 1, 3) profile, broadcasting the length-1 axes."""
    return arr[k if arr.shape[0] > 1 else 0, b if arr.shape[1] > 1 else 0]


@njit(cache=True)
def _friction(pl, v, out):  # pragma: no cover - compiled
    """Stribeck friction of Eq. (5) [N·m] (zero without friction)."""
    # fields are read into locals once: each read of a tuple field costs a reference count
    has, smooth, sigma, vs, dF, Fc, Fv = pl.has_friction, pl.smooth, pl.sigma, pl.vs, pl.dF, \
        pl.Fc, pl.Fv
    for i in range(3):
        if not has:
            out[i] = 0.0
            continue
        if smooth > 0.0:
            s = math.tanh(v[i] / smooth)
        else:
            s = 1.0 if v[i] > 0.0 else (-1.0 if v[i] < 0.0 else 0.0)
        r = v[i] / vs[i]
        r = r * r if sigma == 2.0 else abs(r) ** sigma
        out[i] = (math.exp(-r) * dF[i] + Fc[i]) * s + Fv[i] * v[i]


@njit(cache=True)
def _contact(fo, j, x, xd, F):  # pragma: no cover - compiled
    """Force F [N] of fixture j at the end-effector state; returns whether it touches."""
    a, ub = fo.fx_a[j], fo.fx_b[j]
    if fo.fx_kind[j] == 0:  # half-space: depth max(0, p·n − x·n), normal n = a
        depth = max(fo.fx_off[j] - (x[0] * a[0] + x[1] * a[1] + x[2] * a[2]), 0.0)
        face = -1
    else:  # box a < x < ub: distance to the nearest face, ties to the first of −x … +z
        face, depth = 0, x[0] - a[0]
        for f in range(1, 6):
            d = x[f] - a[f] if f < 3 else ub[f - 3] - x[f - 3]
            if d < depth:
                face, depth = f, d
        depth = max(depth, 0.0)
    if not depth > 0.0:
        return False
    for i in range(3):
        F[i] = a[i] if face < 0 else (-1.0 if face == i else (1.0 if face == i + 3 else 0.0))
    fn = max(fo.fx_k[j] * depth - fo.fx_d[j] * (xd[0] * F[0] + xd[1] * F[1] + xd[2] * F[2]), 0.0)
    for i in range(3):
        F[i] *= fn
    return True


@njit(cache=True, inline="always")
def _forces(fo, ks, b, x, xd, J, ext, internal, F_ext, F_con, ws):  # pragma: no cover
    """External and internal torques [N·m] and task forces [N] at substep index ks."""
    Fe, Fi = _row(fo.F_ext, ks, b), _row(fo.F_int, ks, b)
    Te, Ti = _row(fo.T_ext, ks, b), _row(fo.T_int, ks, b)
    Fint, F, tmp = ws.v[16], ws.v[17], ws.v[18]
    for i in range(3):
        F_ext[i], F_con[i], Fint[i] = Fe[i], 0.0, Fi[i]
    for j in range(fo.fx_kind.shape[0]):
        if _contact(fo, j, x, xd, F):
            external = fo.fx_external[j]
            for i in range(3):
                if external:
                    F_ext[i] += F[i]
                    F_con[i] += F[i]
                else:
                    Fint[i] += F[i]
    tmatvec3(J, F_ext, ext)
    tmatvec3(J, Fint, tmp)
    for i in range(3):
        ext[i] += Te[i]
        internal[i] = tmp[i] + Ti[i]


@njit(cache=True, inline="always")
def _control(ct, es, xr, xdr, xddr, T, Sh, gh, tau, ws):  # pragma: no cover - compiled
    """Impedance (Eq. 3) or PD-gravity (Eq. 4) torque on the estimate model [N·m]."""
    M, Cv, g, x, J, Jdv, xd = T
    v = ws.v
    e, F, r, qdd = v[0], v[1], v[2], v[3]
    K, D, kind, lam = ct.K, ct.D, ct.kind, ct.lam
    for i in range(3):
        e[i] = xr[i] - x[i]
        r[i] = xdr[i] - xd[i] if kind == 0 else -xd[i]
    for i in range(3):
        F[i] = (K[i, 0] * e[0] + K[i, 1] * e[1] + K[i, 2] * e[2]
                + D[i, 0] * r[0] + D[i, 1] * r[1] + D[i, 2] * r[2])
    tmatvec3(J, F, tau)
    if kind == 1:
        for i in range(3):
            tau[i] += gh[i]
        return
    for i in range(3):
        r[i] = xddr[i] - Jdv[i]
    if lam > 0.0:  # damped least squares Jᵀ(JJᵀ + λ²I)⁻¹ r
        JJt, y = ws.m, v[4]
        for i in range(3):
            for j in range(3):
                JJt[i, j] = J[i, 0] * J[j, 0] + J[i, 1] * J[j, 1] + J[i, 2] * J[j, 2]
            JJt[i, i] += lam * lam
        solve3(JJt, r, y, ws.lu)
        tmatvec3(J, y, qdd)
    else:
        solve3(J, r, qdd, ws.lu)
    matvec3(es.M_hat, qdd, e)
    for i in range(3):
        tau[i] = e[i] + (Sh[i] + gh[i] + tau[i])


@njit(cache=True)
def _network(nn, x, xd, xs, h, out):  # pragma: no cover - compiled
    """τ_int ≈ NN(features of [x, ẋ]) [N·m] of the learned model (:class:`TanhNetwork`)."""
    off, gain, W1, b1, W2, b2, Wd = nn.x_offset, nn.x_gain, nn.W1, nn.b1, nn.W2, nn.b2, \
        nn.W_direct
    codes, v0, n_in = nn.features, nn.v0, W1.shape[1]
    for c in range(n_in):
        kind, i = codes[c // 3], c % 3  # x, xdot or tanh(xdot / v0)
        f = x[i] if kind == 0 else (xd[i] if kind == 1 else math.tanh(xd[i] / v0))
        xs[c] = 0.0 if gain[c] == 0.0 else (f - off[c]) / gain[c]
    for j in range(W1.shape[0]):
        s = 0.0
        for c in range(n_in):
            s += xs[c] * W1[j, c]
        h[j] = math.tanh(s + b1[j])
    for o in range(3):
        s = 0.0
        for j in range(W1.shape[0]):
            s += h[j] * W2[o, j]
        s += b2[o]
        if nn.direct:
            d = 0.0
            for c in range(n_in):
                d += xs[c] * Wd[o, c]
            s += d
        out[o] = s * nn.y_gain[o] + nn.y_offset[o]


@njit(cache=True, inline="always")
def _log(buf, row, b, q, v, T, tau, xr, qdd, fric, ext, internal, F_ext, F_con, es, hat, nn,
         nn_out, Nom, rigid, ws):
    """One log row with the ground truth τ_int = internal − [τ_fric + ΔM q̈ + ΔS q̇ + Δg].

    Δ is nominal − estimate; with a rigid payload the nominal robot is the payload-free one
    and the payload's torque −[(M − M_n) q̈ + (C v − C_n v) + (g − g_n)] counts as external.
    """
    M, Cv, g, x, J, Jdv, xd = T  # pragma: no cover - compiled
    Mn, Cvn, gn, Sh, gh = Nom
    H = es.M_hat
    tau_ext, F_e = ws.pay[0], ws.pay[1]
    for i in range(3):
        tau_ext[i], F_e[i] = ext[i], F_ext[i]
    if rigid:
        payload, Jt, F_pay = ws.pay[2], ws.m, ws.pay[3]
        for i in range(3):
            payload[i] = -(((M[i, 0] - Mn[i, 0]) * qdd[0] + (M[i, 1] - Mn[i, 1]) * qdd[1]
                            + (M[i, 2] - Mn[i, 2]) * qdd[2]) + (Cv[i] - Cvn[i]) + (g[i] - gn[i]))
            for j in range(3):
                Jt[i, j] = J[j, i]
        solve3(Jt, payload, F_pay, ws.lu)
        for i in range(3):
            tau_ext[i] = tau_ext[i] + payload[i]
            F_e[i] = F_e[i] + F_pay[i]
    for i in range(3):
        dMq = ((Mn[i, 0] - H[i, 0]) * qdd[0] + (Mn[i, 1] - H[i, 1]) * qdd[1]
               + (Mn[i, 2] - H[i, 2]) * qdd[2])
        tau_int = internal[i] - (fric[i] + dMq + (Cvn[i] - Sh[i]) + (gn[i] - gh[i]))
        vals = (q[i], v[i], tau[i], tau_ext[i], tau_int, tau_ext[i] + tau_int, x[i], xd[i],
                xr[i], F_e[i], F_con[i])
        for s in range(len(vals)):
            buf[s, row, b, i] = vals[s]
        n_obs = hat.shape[0]
        for o in range(n_obs):  # the observers' estimates (n_obs, 3)
            buf[_HAT + o, row, b, i] = hat[o, i]
        if nn.log:  # tau_nn, and tau_ext_hat = tau_hat[sep] − tau_nn
            buf[_HAT + n_obs, row, b, i] = nn_out[i]
            if nn.sep >= 0:
                buf[_HAT + n_obs + 1, row, b, i] = hat[nn.sep, i] - nn_out[i]


@njit(cache=True, inline="always")
def _advance(pl, fo, nn, k, b, q, v, T, Nom, tau, logging, buf, row, es, xr, hat, ws):
    """Integrate one control period (semi-implicit Euler substeps); log at substep 0."""
    M, Cv, g, x, J, Jdv, xd = T
    w, p, substeps = ws.v, pl.p, pl.substeps
    ext, internal, F_ext, F_con = w[10], w[11], w[12], w[13]
    fric, rhs, qdd = w[14], w[15], w[19]
    h = pl.dt / substeps
    for s in range(substeps):
        if s > 0:
            dynamics(p, q, v, M, Cv, g)
            kinematics(p, q, v, x, J, Jdv, xd)
        _forces(fo, k * substeps + s, b, x, xd, J, ext, internal, F_ext, F_con, ws)
        _friction(pl, v, fric)
        for i in range(3):
            rhs[i] = (tau[i] + ext[i] + internal[i]) - Cv[i] - g[i] - fric[i]
        solve3(M, rhs, qdd, ws.lu)
        if s == 0 and logging:
            _log(buf, row, b, q, v, T, tau, xr, qdd, fric, ext, internal, F_ext, F_con, es,
                 hat, nn, w[6], Nom, pl.rigid, ws)
        for i in range(3):
            v[i] = v[i] + h * qdd[i]
            q[i] = q[i] + h * v[i]


@njit(cache=True)
def _check(pl, q, v):  # pragma: no cover - compiled
    """Divergence code of a state and the offending joint."""
    for i in range(3):
        if not (math.isfinite(q[i]) and math.isfinite(v[i])):
            return NON_FINITE, i
    lower, upper = pl.lower, pl.upper
    for i in range(3):
        if q[i] < lower[i] or q[i] > upper[i]:
            return PAST_LIMIT, i
    return OK, 0


@njit(cache=True, inline="always")
def _estimate(pl, es, q, v, M, Cv, g, ws):  # pragma: no cover - compiled
    """Nominal terms (M_n, C_n v, g_n) and the estimate's Ŝ q̇ = (1 − e) S q̇, ĝ = (1 − e) g.

    The nominal robot is the plant, or the payload-free robot under a rigid payload; the
    estimate scales the nominal terms, or those of its own (perturbed, identified) robot.
    """
    Mn, Cvn, gn, Sh, gh = ws.nm, ws.nv[0], ws.nv[1], ws.nv[2], ws.nv[3]
    if pl.rigid:
        dynamics(pl.p_nom, q, v, Mn, Cvn, gn)
    else:
        Mn, Cvn, gn = M, Cv, g
    Cs, gs = Cvn, gn
    if es.own:
        Cs, gs = ws.nv[4], ws.nv[5]
        dynamics(es.p, q, v, ws.em, Cs, gs)
    k = es.k
    for i in range(3):
        Sh[i], gh[i] = k * Cs[i], k * gs[i]
    return Mn, Cvn, gn, Sh, gh


@njit(cache=True, inline="always")
def _period(pl, es, ct, ob, fo, nn, ref, st, buf, k, b, log_every, T, tau, ws):  # pragma: no cover
    """One control period of run b; returns the divergence code and joint."""
    q, v, hats, tau_applied = st.q[b], st.v[b], st.hat[:, b], st.tau[b]
    M, Cv, g, x, J, Jdv, xd = T
    dynamics(pl.p, q, v, M, Cv, g)
    kinematics(pl.p, q, v, x, J, Jdv, xd)
    Nom = _estimate(pl, es, q, v, M, Cv, g, ws)
    Sh, gh = Nom[3], Nom[4]
    if k > 0 and hats.shape[0] > 0:
        n_new = ws.v[5]
        for i in range(3):
            n_new[i] = Sh[i] + gh[i]
        observe(ob, st, b, q, v, n_new, pl.dt, ws.o, ws.m6)
    logging = k % log_every == 0
    learned, nn_out = nn.compensate, ws.v[6]
    if learned or (logging and nn.log):
        _network(nn, x, xd, ws.xs, ws.h, nn_out)
    xr = _row(ref.x, k, b)
    _control(ct, es, xr, _row(ref.xd, k, b), _row(ref.xdd, k, b), T, Sh, gh, tau, ws)
    comp, saturate, limit = ob.comp, ct.saturate, ct.limit
    for i in range(3):
        if not math.isfinite(tau[i]):
            return TORQUE_NON_FINITE, i
        if comp >= 0:
            tau[i] -= hats[comp, i]
        elif learned:
            tau[i] -= nn_out[i]
        if saturate:
            tau[i] = min(max(tau[i], -limit[i]), limit[i])
        tau_applied[i] = tau[i]
    _advance(pl, fo, nn, k, b, q, v, T, Nom, tau, logging, buf, k // log_every, es, xr, hats,
             ws)
    return _check(pl, q, v)


@njit(cache=True, nogil=True)
def run_periods(k0, k1, b0, b1, pl, es, ct, ob, fo, nn, ref, st, buf, log_every, status):
    """Advance runs [b0, b1) through the periods [k0, k1); divergence codes into ``status``.

    Runs only touch their own rows of the state, log and status arrays, and the GIL is
    released, so disjoint run ranges can advance in parallel threads.
    """
    T = (np.empty((3, 3)), np.empty(3), np.empty(3), np.empty(3), np.empty((3, 3)),
         np.empty(3), np.empty(3))
    tau = np.empty(3)
    ws = Workspace(np.empty((20, 3)), np.empty((3, 3)), np.empty((3, 4)), np.empty((6, 6, 6)),
                   np.empty((8, 3)), np.empty(nn.W1.shape[1]), np.empty(nn.W1.shape[0]),
                   np.empty((3, 3)), np.empty((6, 3)), np.empty((3, 3)), np.empty((4, 3)))
    for b in range(b0, b1):
        if status[b, 0] != OK:
            continue
        for k in range(k0, k1):
            code, joint = _period(pl, es, ct, ob, fo, nn, ref, st, buf, k, b, log_every, T, tau,
                                  ws)
            if code != OK:
                status[b, 0], status[b, 1], status[b, 2] = code, k, joint
                break
