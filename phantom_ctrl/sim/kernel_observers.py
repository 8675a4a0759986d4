"""The observers (NDOB, GMO, ESO, position ESO, DKF, SMO) as compiled per-run updates, any n.

Each function advances one observer of run b by one period, as its class in
:mod:`phantom_ctrl.observers` does, and writes τ̂_dist [N·m] into its row of ``st.hat``. They
share the estimate's n = Ŝ q̇ + ĝ at the previous and the new sample and the trapezoidal
interval averages of :class:`~phantom_ctrl.observers.acceleration.ModelAcceleration`,

    Ā = ½(M̂_{k-1}⁻¹ + M̂_k⁻¹),  ā = ½[M̂_{k-1}⁻¹(τ − n_{k-1}) + M̂_k⁻¹(τ − n_k)],  δ = a_k − a_{k-1},

formed once per period (:func:`observe`) for a constant or a configuration-dependent M̂.
Parameters (``ob``) and states (``st``) are the namedtuples of :mod:`phantom_ctrl.sim.lowering`.
"""

from __future__ import annotations

import math

from numba import njit

from phantom_ctrl.sim.kernel_linalg import inverse, matmul, matvec, solve

__all__ = ["observe", "NDOB", "GMO", "ESO", "ESO_POSITION", "DKF", "SMO", "N_KINDS"]

NDOB, GMO, ESO, ESO_POSITION, DKF, SMO = 0, 1, 2, 3, 4, 5
N_KINDS = 6


@njit(cache=True, _nrt=False)
def _ndob(ob, st, b, v, tau, n_prev, n_new, Abar, abar, dt, ws, wm):  # pragma: no cover
    """NDOB, Eq. (7): z_k from z_{k-1} (explicit or implicit Euler), τ̂ = z + Y q̇."""
    n = v.shape[0]
    w, a_own, f, p, La = ws[0], ws[1], ws[2], ws[3], ws[4]
    z, p_prev, hat = st.nd_z[b], st.nd_p[b], st.hat[ob.slot[NDOB], b]
    Y, explicit = ob.nd_Y, ob.nd_explicit
    if ob.nd_own:  # the observer's own constant M̂
        for i in range(n):
            w[i] = tau[i] - 0.5 * (n_prev[i] + n_new[i])
        matvec(ob.nd_A, w, a_own)
        abar = a_own
    L = ob.nd_L
    if not ob.nd_fixed:  # L̄ = Y Ā, with the configuration-dependent M̂
        L = wm[0][:n, :n]
        matmul(Y, Abar, L, False)
    matvec(Y, abar, f)
    matvec(Y, v, p)
    for i in range(n):
        w[i] = z[i] + p_prev[i] if explicit else p[i]
    matvec(L, w, La)
    for i in range(n):
        w[i] = z[i] - dt * f[i] - dt * La[i]
    if explicit:
        for i in range(n):
            z[i] = w[i]
    elif ob.nd_fixed:
        matvec(ob.nd_W, w, z)
    else:  # (I + h L̄) z = w
        IL = wm[1][:n, :n]
        for i in range(n):
            for j in range(n):
                IL[i, j] = (1.0 if i == j else 0.0) + dt * L[i, j]
        solve(IL, w, z, wm[2])
    for i in range(n):
        p_prev[i] = p[i]
        hat[i] = z[i] + p[i]


@njit(cache=True, _nrt=False)
def _gmo(ob, st, b, v, tau, n_prev, n_new, M_new, dt, ws):  # pragma: no cover - compiled
    """GMO (general form): r_k = a r_{k-1} + (1 − a)[½(M̂_k + M̂_{k-1})Δq̇/h − τ + n̄]."""
    n = v.shape[0]
    dv, dp = ws[0], ws[1]
    v_prev, M_prev, hat, a = st.gm_v[b], st.gm_M[b], st.hat[ob.slot[GMO], b], ob.gm_a
    for i in range(n):
        dv[i] = v[i] - v_prev[i]
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += 0.5 * (M_new[i, j] + M_prev[i, j]) * dv[j]
        dp[i] = s
    for i in range(n):
        x = dp[i] / dt - tau[i] + 0.5 * (n_new[i] + n_prev[i])
        hat[i] = a[i] * hat[i] + (1.0 - a[i]) * x
        v_prev[i] = v[i]
        for j in range(n):
            M_prev[i, j] = M_new[i, j]


@njit(cache=True, _nrt=False)
def _smo(ob, st, b, v, tau, n_prev, n_new, M_new, dt):  # pragma: no cover - compiled
    """Super-twisting momentum observer: P += h x, σ = P − P̂, r = ζ + K1σ + S1√|σ| sgn σ."""
    n = v.shape[0]
    v_prev, M_prev, P, Ph, zeta = st.sm_v[b], st.sm_M[b], st.sm_P[b], st.sm_Ph[b], st.sm_z[b]
    hat, K1, K2, S1, S2 = st.hat[ob.slot[SMO], b], ob.sm_K1, ob.sm_K2, ob.sm_S1, ob.sm_S2
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += 0.5 * (M_new[i, j] + M_prev[i, j]) * (v[j] - v_prev[j])
        x = s / dt - tau[i] + 0.5 * (n_new[i] + n_prev[i])
        P[i] = P[i] + dt * x
    for i in range(n):
        sigma = P[i] - Ph[i]
        sgn = 1.0 if sigma > 0.0 else (-1.0 if sigma < 0.0 else 0.0)
        r = zeta[i] + K1[i] * sigma + S1[i] * math.sqrt(abs(sigma)) * sgn
        Ph[i] = Ph[i] + dt * r
        zeta[i] = zeta[i] + dt * (K2[i] * sigma + S2[i] * sgn)
        hat[i] = r
        v_prev[i] = v[i]
        for j in range(n):
            M_prev[i, j] = M_new[i, j]


@njit(cache=True, _nrt=False)
def _eso(Phi, Gamma, gain, M, z, meas, abar, delta, dt, hat, f):  # pragma: no cover - compiled
    """Linear ESO of order 2 (measures q̇) or 3 (measures q), per joint; τ̂ = M̂ f̂."""
    n, order = meas.shape[0], Phi.shape[0]
    zb0, zb1, zb2 = 0.0, 0.0, 0.0
    for j in range(n):
        zj = z[j]
        for i in range(order):
            s = 0.0
            for m in range(order):
                s += zj[m] * Phi[i, m]
            s += abar[j] * Gamma[i]
            if i == 0:
                zb0 = s
            elif i == 1:
                zb1 = s
            else:
                zb2 = s
        if order == 3:  # position row: ∫∫a over the period = h²/2 (ā − δ/6)
            zb0 -= (dt * dt / 12.0) * delta[j]
        err = meas[j] - zb0
        zj[0] = zb0 + err * gain[j, 0]
        zj[1] = zb1 + err * gain[j, 1]
        if order == 3:
            zj[2] = zb2 + err * gain[j, 2]
        f[j] = zj[order - 1]
    matvec(M, f, hat)


@njit(cache=True, _nrt=False)
def _dkf(ob, st, b, v, abar, Abar, M_new, const, dt, ws, wm):  # pragma: no cover - compiled
    """Kalman filter on [q̇; τ_dist] (2n states), velocity measured; τ̂ = x[n:]."""
    n = v.shape[0]
    m2 = 2 * n
    xp, e = wm[9][0, :m2], ws[1]
    x, P = st.dk_x[b], st.dk_P[b]
    Pp, T, K, IKC = wm[0][:m2, :m2], wm[1][:m2, :m2], wm[2][:m2, :n], wm[3][:m2, :m2]
    Sinv, scratch = wm[4][:n, :n], wm[5]
    F, Q = ob.dk_F, ob.dk_Q
    if not const:  # F = [[I, hĀ], [0, I]], Q = diag(q_p, M̂ diag(ω⁴h²r) M̂ᵀ) at this sample
        F, Q = wm[6][:m2, :m2], wm[7][:m2, :m2]
        for i in range(m2):
            for j in range(m2):
                F[i, j] = 1.0 if i == j else 0.0
                Q[i, j] = 0.0
        for i in range(n):
            Q[i, i] = ob.dk_qp[i]
            for j in range(n):
                F[i, n + j] = dt * Abar[i, j]
                s = 0.0
                for k in range(n):
                    s += M_new[i, k] * ob.dk_w[k] * M_new[j, k]
                Q[n + i, n + j] = s
    matvec(F, x, xp)
    for i in range(n):
        xp[i] += dt * abar[i]
    matmul(F, P, T, False)
    matmul(T, F, Pp, True)
    for i in range(m2):
        for j in range(m2):
            Pp[i, j] += Q[i, j]
    S = T[:n, :n]
    for i in range(n):
        for j in range(n):
            S[i, j] = Pp[i, j] + ob.dk_R[i, j]
    inverse(S, Sinv, scratch)
    for j in range(m2):  # K = (S⁻¹ P_pred[:n, :])ᵀ, (2n, n)
        for i in range(n):
            s = 0.0
            for m in range(n):
                s += Sinv[i, m] * Pp[m, j]
            K[j, i] = s
    for i in range(n):
        e[i] = v[i] - xp[i]
    for i in range(m2):
        s = 0.0
        for j in range(n):
            s += K[i, j] * e[j]
        x[i] = xp[i] + s
    for i in range(m2):  # Joseph form P = (I − KC) P_pred (I − KC)ᵀ + K R Kᵀ
        for j in range(m2):
            IKC[i, j] = (1.0 if i == j else 0.0) - (K[i, j] if j < n else 0.0)
    matmul(IKC, Pp, T, False)
    matmul(T, IKC, P, True)
    r = ob.dk_r
    for i in range(m2):
        for j in range(m2):
            s = 0.0
            for m in range(n):
                s += K[i, m] * r[m] * K[j, m]
            P[i, j] += s
    for i in range(m2):
        for j in range(i + 1, m2):
            P[i, j] = P[j, i] = 0.5 * (P[i, j] + P[j, i])
    hat = st.hat[ob.slot[DKF], b]
    for i in range(n):
        hat[i] = x[n + i]


@njit(cache=True, _nrt=False)
def observe(ob, st, b, q, v, n_new, A_new, M_new, const, dt, ws, wm):  # pragma: no cover
    """Update every enabled observer of run b with the torque of the last period.

    ``A_new`` = M̂_k⁻¹ and ``M_new`` = M̂_k at the new sample; ``const``: M̂ does not change.
    """
    n = q.shape[0]
    tau, n_prev, A_prev, slot = st.tau[b], st.n[b], st.A[b], ob.slot
    abar, delta, w, a_prev = ws[8], ws[9], ws[10], ws[11]
    Abar = wm[8][:n, :n]
    if const:  # ā = A (τ − ½(n_prev + n_new)), δ = A (n_prev − n_new)
        for i in range(n):
            w[i] = tau[i] - 0.5 * (n_prev[i] + n_new[i])
        matvec(A_new, w, abar)
        for i in range(n):
            w[i] = n_prev[i] - n_new[i]
        matvec(A_new, w, delta)
        Abar = A_new
    else:
        for i in range(n):
            w[i] = tau[i] - n_prev[i]
        matvec(A_prev, w, a_prev)
        for i in range(n):
            w[i] = tau[i] - n_new[i]
        matvec(A_new, w, delta)
        for i in range(n):
            abar[i] = 0.5 * (a_prev[i] + delta[i])
            delta[i] = delta[i] - a_prev[i]
            for j in range(n):
                Abar[i, j] = 0.5 * (A_prev[i, j] + A_new[i, j])
    if slot[NDOB] >= 0:
        _ndob(ob, st, b, v, tau, n_prev, n_new, Abar, abar, dt, ws, wm)
    if slot[GMO] >= 0:
        _gmo(ob, st, b, v, tau, n_prev, n_new, M_new, dt, ws)
    if slot[ESO] >= 0:
        _eso(ob.es_Phi, ob.es_Gamma, ob.es_gain, M_new, st.es_z[b], v, abar, delta, dt,
             st.hat[slot[ESO], b], ws[0])
    if slot[ESO_POSITION] >= 0:
        _eso(ob.ep_Phi, ob.ep_Gamma, ob.ep_gain, M_new, st.ep_z[b], q, abar, delta, dt,
             st.hat[slot[ESO_POSITION], b], ws[0])
    if slot[DKF] >= 0:
        _dkf(ob, st, b, v, abar, Abar, M_new, const, dt, ws, wm)
    if slot[SMO] >= 0:
        _smo(ob, st, b, v, tau, n_prev, n_new, M_new, dt)
    for i in range(n):
        n_prev[i] = n_new[i]
        for j in range(n):
            A_prev[i, j] = A_new[i, j]
