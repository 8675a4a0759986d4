"""The observers inside the compiled loop: each one's own compiled step, for any n.

Every observer module of :mod:`phantom_ctrl.observers` holds its step (``ndob_step``,
``gmo_step``, ``eso_step``, ``dkf_step``, ``smo_step``), which its class calls for each run
of a batch and which :func:`observe` calls here: the equations exist once. :func:`observe`
forms the interval averages Ā, ā, δ of :func:`~phantom_ctrl.observers.acceleration
.interval_averages` once per period for all of them, for a constant or configuration-dependent
M̂, and hands each enabled observer its parameters (``ob``) and state (``st``), the namedtuples
of :mod:`phantom_ctrl.sim.lowering`.
"""

from __future__ import annotations

from numba import njit

from phantom_ctrl.linalg import INTERNAL
from phantom_ctrl.observers.acceleration import interval_averages
from phantom_ctrl.observers.base import COMPILED
from phantom_ctrl.observers.dkf import dkf_step
from phantom_ctrl.observers.eso import eso_step
from phantom_ctrl.observers.gmo import gmo_step
from phantom_ctrl.observers.ndob import ndob_step
from phantom_ctrl.observers.smo import smo_step

__all__ = ["observe", "NDOB", "GMO", "ESO", "ESO_POSITION", "DKF", "SMO", "N_KINDS"]

# the slots of the observers in ``ob.slot``, in the order the observer classes declare
NDOB, GMO, ESO, ESO_POSITION, DKF, SMO = (COMPILED.index(name) for name in (
    "ndob", "gmo", "eso", "eso_position", "dkf", "smo"))
N_KINDS = len(COMPILED)


@njit(cache=True, _nrt=False, **INTERNAL)
def observe(ob, st, b, q, v, n_new, A_new, M_new, const, dt, ws, wm):  # pragma: no cover
    """Update every enabled observer of run b with the torque of the last period.

    ``A_new`` = M̂_k⁻¹ and ``M_new`` = M̂_k at the new sample; ``const``: M̂ does not change.
    """
    n = q.shape[0]
    tau, n_prev, A_prev, slot = st.tau[b], st.n[b], st.A[b], ob.slot
    abar, delta, w, a_prev = ws[8], ws[9], ws[10], ws[11]
    Abar = wm[8][:n, :n]
    interval_averages(const, A_prev, A_new, tau, n_prev, n_new, Abar, abar, delta, w, a_prev)
    if slot[NDOB] >= 0:
        Ab, ab = Abar, abar
        if ob.nd_own:  # the observer's own constant M̂
            Ab, ab = wm[9][:n, :n], ws[7]
            interval_averages(True, ob.nd_A, ob.nd_A, tau, n_prev, n_new, Ab, ab, ws[6], w,
                              a_prev)
        ndob_step(ob.nd_Y, ob.nd_L, ob.nd_W, ob.nd_fixed, ob.nd_explicit, st.nd_z[b],
                  st.nd_p[b], st.hat[slot[NDOB], b], v, Ab, ab, dt, ws, wm)
    if slot[GMO] >= 0:
        gmo_step(ob.gm_a, M_new, st.gm_M[b], st.gm_v[b], st.hat[slot[GMO], b], v, tau, n_prev,
                 n_new, dt, ws[5])
    if slot[ESO] >= 0:
        eso_step(ob.es_Phi, ob.es_Gamma, ob.es_gain, M_new, st.es_z[b], v, abar, delta, dt,
                 st.hat[slot[ESO], b], ws[0])
    if slot[ESO_POSITION] >= 0:
        eso_step(ob.ep_Phi, ob.ep_Gamma, ob.ep_gain, M_new, st.ep_z[b], q, abar, delta, dt,
                 st.hat[slot[ESO_POSITION], b], ws[0])
    if slot[DKF] >= 0:
        dkf_step(ob.dk_F, ob.dk_Q, ob.dk_R, ob.dk_r, ob.dk_qp, ob.dk_w, const, st.dk_x[b],
                 st.dk_P[b], st.hat[slot[DKF], b], v, abar, Abar, M_new, dt, ws, wm)
    if slot[SMO] >= 0:
        smo_step(ob.sm_K1, ob.sm_K2, ob.sm_S1, ob.sm_S2, M_new, st.sm_M[b], st.sm_v[b],
                 st.sm_P[b], st.sm_Ph[b], st.sm_z[b], st.hat[slot[SMO], b], v, tau, n_prev,
                 n_new, dt, ws[5])
    for i in range(n):
        n_prev[i] = n_new[i]
        for j in range(n):
            A_prev[i, j] = A_new[i, j]
