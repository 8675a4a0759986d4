"""The four observers of the paper (NDOB, GMO, ESO, DKF) as compiled per-run updates.

Each function advances one observer of run b by one period, exactly as its NumPy class in
:mod:`phantom_ctrl.observers` does for a constant M̂ (the only case the compiled loop
lowers), and writes τ̂_dist [N·m] into its row of ``st.hat``. They share the estimate's
n = Ŝ q̇ + ĝ at the previous and the new sample (``n_prev``, ``n_new``) and the trapezoidal
model acceleration ā = M̂⁻¹ (τ_{k-1} − ½(n_prev + n_new)) of
:class:`~phantom_ctrl.observers.acceleration.ModelAcceleration`. Parameters (``ob``) and
states (``st``) are the namedtuples of :mod:`phantom_ctrl.sim.lowering`.
"""

from __future__ import annotations

from numba import njit

from phantom_ctrl.sim.kernel_linalg import matmul, matvec, solve3

__all__ = ["observe", "NDOB", "GMO", "ESO", "ESO_POSITION", "DKF"]

NDOB, GMO, ESO, ESO_POSITION, DKF = 0, 1, 2, 3, 4


@njit(cache=True)
def _model_acc(A, tau, n_prev, n_new, w, out):  # pragma: no cover - compiled
    """ā = A (τ − ½(n_prev + n_new)) [rad/s²] (w: scratch)."""
    for i in range(3):
        w[i] = tau[i] - 0.5 * (n_prev[i] + n_new[i])
    matvec(A, w, out)


@njit(cache=True, inline="always")
def _ndob(ob, st, b, v, tau, n_prev, n_new, dt, ws):  # pragma: no cover - compiled
    """NDOB, Eq. (7): z_k from z_{k-1} (explicit or implicit Euler), τ̂ = z + Y q̇."""
    # fields are read into locals once: each read of a tuple field costs a reference count
    w, a_bar, f, p = ws[0], ws[1], ws[2], ws[3]
    z, p_prev, hat = st.nd_z[b], st.nd_p[b], st.hat[ob.slot[NDOB], b]
    Y, explicit = ob.nd_Y, ob.nd_explicit
    _model_acc(ob.nd_A, tau, n_prev, n_new, w, a_bar)
    matvec(Y, a_bar, f)
    matvec(Y, v, p)
    for i in range(3):
        w[i] = z[i] + p_prev[i] if explicit else p[i]
    matvec(ob.nd_L, w, a_bar)
    for i in range(3):
        w[i] = z[i] - dt * f[i] - dt * a_bar[i]
    if explicit:
        for i in range(3):
            z[i] = w[i]
    else:
        matvec(ob.nd_W, w, z)
    for i in range(3):
        p_prev[i] = p[i]
        hat[i] = z[i] + p[i]


@njit(cache=True, inline="always")
def _gmo(ob, st, b, v, tau, n_prev, n_new, dt, ws):  # pragma: no cover - compiled
    """GMO (general form): r_k = a r_{k-1} + (1 − a)[M̂ Δq̇/h − τ + ½(n_prev + n_new)]."""
    dv, dp = ws[0], ws[1]
    v_prev, hat, a = st.gm_v[b], st.hat[ob.slot[GMO], b], ob.gm_a
    for i in range(3):
        dv[i] = v[i] - v_prev[i]
    matvec(ob.gm_M, dv, dp)
    for i in range(3):
        x = dp[i] / dt - tau[i] + 0.5 * (n_new[i] + n_prev[i])
        hat[i] = a[i] * hat[i] + (1.0 - a[i]) * x
        v_prev[i] = v[i]


@njit(cache=True)
def _eso(Phi, Gamma, gain, A, M, z, meas, tau, n_prev, n_new, dt, hat, ws):  # pragma: no cover
    """Linear ESO of order 2 (measures q̇) or 3 (measures q), per joint; τ̂ = M̂ f̂."""
    w, a_bar, delta, zb, f = ws[0], ws[1], ws[2], ws[3], ws[4]
    order = Phi.shape[0]
    _model_acc(A, tau, n_prev, n_new, w, a_bar)
    if order == 3:
        for i in range(3):
            w[i] = n_prev[i] - n_new[i]
        matvec(A, w, delta)
    for j in range(3):
        for i in range(order):
            s = 0.0
            for m in range(order):
                s += z[j, m] * Phi[i, m]
            zb[i] = s + a_bar[j] * Gamma[i]
        if order == 3:  # position row: ∫∫a over the period = h²/2 (ā − δ/6)
            zb[0] -= (dt * dt / 12.0) * delta[j]
        err = meas[j] - zb[0]
        for i in range(order):
            z[j, i] = zb[i] + err * gain[j, i]
        f[j] = z[j, order - 1]
    matvec(M, f, hat)


@njit(cache=True, inline="always")
def _dkf(ob, st, b, v, tau, n_prev, n_new, dt, ws, wm):  # pragma: no cover - compiled
    """Kalman filter on [q̇; τ_dist] (6 states), velocity measured; τ̂ = x[3:]."""
    w, a_bar, e, col = ws[0], ws[1], ws[2], ws[3]
    xp, Pp, T, K, S, lu = ws[4], wm[0], wm[1], wm[2], wm[3][:3, :3], wm[4][:3, :4]
    x, P, F, Q, R = st.dk_x[b], st.dk_P[b], ob.dk_F, ob.dk_Q, ob.dk_R
    _model_acc(ob.dk_A, tau, n_prev, n_new, w, a_bar)
    matvec(F, x, xp)
    for i in range(3):
        xp[i] += dt * a_bar[i]
    matmul(F, P, T, False)
    matmul(T, F, Pp, True)
    for i in range(6):
        for j in range(6):
            Pp[i, j] += Q[i, j]
    for i in range(3):
        for j in range(3):
            S[i, j] = Pp[i, j] + R[i, j]
    for j in range(6):  # K = (S⁻¹ P_pred[:3, :])ᵀ, (6, 3)
        solve3(S, Pp[:3, j], col, lu)
        for i in range(3):
            K[j, i] = col[i]
    _dkf_correct(ob.dk_r, x, P, xp, Pp, K, T, v, e, wm[5])
    hat = st.hat[ob.slot[DKF], b]
    for i in range(3):
        hat[i] = x[3 + i]


@njit(cache=True, inline="always")
def _dkf_correct(r, x, P, xp, Pp, K, T, v, e, ws_ikc):  # pragma: no cover - compiled
    """X = x_pred + K (q̇ − x_pred[:3]); Joseph form P = (I − KC) P_pred (I − KC)ᵀ + K R Kᵀ."""
    for i in range(3):
        e[i] = v[i] - xp[i]
    for i in range(6):
        x[i] = xp[i] + K[i, 0] * e[0] + K[i, 1] * e[1] + K[i, 2] * e[2]
    IKC = ws_ikc
    for i in range(6):
        for j in range(6):
            IKC[i, j] = (1.0 if i == j else 0.0) - (K[i, j] if j < 3 else 0.0)
    matmul(IKC, Pp, T, False)
    matmul(T, IKC, P, True)
    for i in range(6):
        for j in range(6):
            P[i, j] += (K[i, 0] * r[0] * K[j, 0] + K[i, 1] * r[1] * K[j, 1]
                        + K[i, 2] * r[2] * K[j, 2])
    for i in range(6):
        for j in range(i + 1, 6):
            P[i, j] = P[j, i] = 0.5 * (P[i, j] + P[j, i])


@njit(cache=True, inline="always")
def observe(ob, st, b, q, v, n_new, dt, ws, wm):  # pragma: no cover - compiled
    """Update every enabled observer of run b with the torque of the last period."""
    tau, n_prev, slot = st.tau[b], st.n[b], ob.slot
    if slot[NDOB] >= 0:
        _ndob(ob, st, b, v, tau, n_prev, n_new, dt, ws)
    if slot[GMO] >= 0:
        _gmo(ob, st, b, v, tau, n_prev, n_new, dt, ws)
    if slot[ESO] >= 0:
        _eso(ob.es_Phi, ob.es_Gamma, ob.es_gain, ob.es_A, ob.es_M, st.es_z[b], v, tau,
             n_prev, n_new, dt, st.hat[slot[ESO], b], ws)
    if slot[ESO_POSITION] >= 0:
        _eso(ob.ep_Phi, ob.ep_Gamma, ob.ep_gain, ob.ep_A, ob.ep_M, st.ep_z[b], q, tau,
             n_prev, n_new, dt, st.hat[slot[ESO_POSITION], b], ws)
    if slot[DKF] >= 0:
        _dkf(ob, st, b, v, tau, n_prev, n_new, dt, ws, wm)
    for i in range(3):
        n_prev[i] = n_new[i]
