"""The compiled 1 kHz loop: the control period of :mod:`phantom_ctrl.sim.engine` in Numba, any n.

The same period as the NumPy engine (docs/design.md, "one control period"), for the
component set that :mod:`phantom_ctrl.sim.core.compiled` lowers to plain arrays: the plant and the
estimate model as compiled rigid-body terms of any tree (:mod:`phantom_ctrl.model.rbd_kernels`)
or as the PHANToM closed form (:mod:`phantom_ctrl.model.phantom_kernels`), behind one
:func:`robot_terms`; Stribeck friction; the impedance (Eq. 3, with the null-space posture term
and damped least-squares J⁻¹) or PD-gravity (Eq. 4) law on a constant or configuration-dependent
M̂; the observers of :mod:`phantom_ctrl.sim.core.kernel_observers`; compensation with one of
their estimates or the learned network; saturation; time-only task forces and joint torques
(precomputed per substep); virtual fixtures (half-space, box); the log with its ground truth.

Runs are independent, so each run advances through the periods [k0, k1) in turn; a run that
diverges stops and leaves its code in ``status[b] = (code, period, joint)`` (codes below).
The arguments are the namedtuples of :mod:`phantom_ctrl.sim.core.compiled` and
:mod:`phantom_ctrl.sim.core.lowering` and the state arrays, which are updated in place so that a
horizon can be run in chunks (for the progress bar).
"""

from __future__ import annotations

import inspect
import math
from collections import namedtuple
from typing import Any

import numpy as np
from numba import types
from numba.extending import overload

from phantom_ctrl.controllers.base import ControlInput, control_law, law_data
from phantom_ctrl.disturbances.virtual_fixture import fixture_force
from phantom_ctrl.io.log import JOINT_SIGNALS, TASK_SIGNALS
from phantom_ctrl.jit import define, njit
from phantom_ctrl.learning.domain import domain_check
from phantom_ctrl.learning.features import feature_step
from phantom_ctrl.learning.network import network_std_step, network_step
from phantom_ctrl.learning.separation import separate_into
from phantom_ctrl.linalg import INTERNAL, inverse, tmatvec
from phantom_ctrl.model.estimate import scale_terms
from phantom_ctrl.model.friction import stribeck_torque
from phantom_ctrl.model.phantom_kernels import dynamics, kinematics
from phantom_ctrl.model.rbd_kernels import rbd_dynamics, rbd_terms, workspace
from phantom_ctrl.sensors import actuate, filtered_difference, sense
from phantom_ctrl.sim.core.kernel_observers import ObserverSample, observe
from phantom_ctrl.sim.core.plant_step import (
    ModelTerms,
    acceleration,
    force_from_torque,
    internal_truth,
    payload_torque,
    semi_implicit_euler,
)

__all__ = ["run_periods", "scratch", "robot_terms", "estimation_step",
           "learned_signals", "sensed_state", "applied_torque", "loop_workspace", "Estimation",
           "LoopModel", "LoopOutput", "LoopScratch", "JOINT_SIGNALS",
           "TASK_SIGNALS", "OK", "NON_FINITE", "PAST_LIMIT", "TORQUE_NON_FINITE", "ClosedForm",
           "RigidBodyForm", "NetworkArrays", "NoNetwork", "Terms", "terms_arrays", "Workspace"]

OK, NON_FINITE, PAST_LIMIT, TORQUE_NON_FINITE = 0, 1, 2, 3
_HAT = len(JOINT_SIGNALS)
# the log's rows by name, from its one layout (phantom_ctrl.io.log: the columns' names and order)
J_Q, J_V, J_TAU, J_EXT, J_INT, J_DIST = (JOINT_SIGNALS.index(name) for name in (
    "q", "v", "tau_cmd", "tau_ext", "tau_int", "tau_dist"))
K_X, K_XD, K_XR, K_F, K_FC = (TASK_SIGNALS.index(name) for name in (
    "x", "xdot", "x_des", "F_ext", "F_contact"))
# Scratch reused by every period (no allocation in the loop), by name. Joint vectors v (n each):
V_NN, V_NN_STD = 0, 1  # the network's τ_int [N·m] and its predictive std
V_QDD_NN, V_OOD_STD, V_OOD_ACC, V_OOD = 2, 3, 4, 5  # its domain check: q̈ estimate, flags
V_SH, V_GH, V_N_NEW = 6, 7, 8  # the estimate's Ŝq̇, ĝ and their sum n at the new sample
V_CVN, V_GN, V_CV_OWN, V_G_OWN = 9, 10, 11, 12  # the nominal and the estimate robot's C v, g
V_EXT, V_INTERNAL, V_FRIC, V_RHS, V_QDD = 13, 14, 15, 16, 17  # the plant's torques, its q̈
V_TAU_EXT, V_PAYLOAD, V_TMP = 18, 19, 20  # the log's τ_ext, a rigid payload's torque; temp
V_QM, V_VM, V_CVN_TRUE, V_GN_TRUE, V_TAU_PLANT = 21, 22, 23, 24, 25  # the sensors' rows
N_V = 26
# task vectors t (3 each): the external, internal, fixture and contact forces [N], the log's
# external and payload forces, and a temporary
T_F_EXT, T_F_INT, T_F_FIX, T_F_CON, T_F_LOG, T_F_PAY, T_TMP = 0, 1, 2, 3, 4, 5, 6
N_T = 7
# n × n matrices m: the nominal robot's M (at the measured and at the true state), the
# estimate robot's own M, and M̂⁻¹
M_NOM, M_OWN, M_INV, M_NOM_TRUE = 0, 1, 2, 3
N_M = 4
# Then a 3 × n matrix x3, the LU scratch lu (n, 2n + 1) and lu3 (3, 7), a 3 × 3 matrix s3, the
# observers' rows o and matrices om (their own numbering: sim/core/kernel_observers.py), the
# network's features xi, scaled inputs xs and hidden units h. The rigid-body scratch of the
# plant, the payload-free robot and the estimate's own robot is RobotWork.
Workspace = namedtuple("Workspace", "v t m x3 lu lu3 s3 o om xi xs h")
#: The terms of one robot at one state, by name (as DynamicsTerms of one run): M (n, n), C v,
#: g (n,), x (3,), J (3, n), J̇ q̇ and ẋ (3,).
Terms = namedtuple("Terms", "M Cv g x J Jdot_v xdot")
#: What a log row is made of, besides the scratch rows: the true state, the plant's terms,
#: the commanded and the applied torque [N·m], the reference x_d [m], M̂, the observers'
#: estimates (n_obs, n), the nominal terms (M_n, C_n v, g_n, Ŝ q̇, ĝ) and the sensed (q, v, x, ẋ).
LogInput = namedtuple("LogInput", "q v T tau tau_plant xr Mh hat Nom sensed")
# the rigid-body scratch of the plant, the payload-free robot and the estimate's own robot
RobotWork = namedtuple("RobotWork", "plant nominal estimate")
#: The estimation half's components, as the loop and the online estimator lower them: the
#: plant's constants pl, the robots' compiled forms (the plant rp, the payload-free robot rn,
#: the estimate's own robot re: None when the run has none), the estimate es, inv (True when
#: a varying M̂ is inverted every period, else None), the observers ob, the learned model nn
#: and the sensors se (None without sensors).
Estimation = namedtuple("Estimation", "pl rp rn re es inv ob nn se")
#: The loop's components: the estimation half, the controller ct (its compiled law ct.law),
#: the disturbances' forces fo and the reference ref.
LoopModel = namedtuple("LoopModel", "est ct fo ref")
#: The loop's outputs: the joint and task blocks of the log, written every log_every-th
#: period, and the runs' status (code, period, joint).
LoopOutput = namedtuple("LoopOutput", "jb tb log_every status")
#: One thread's scratch (:func:`scratch`): the plant's terms T, those of the measured state
#: Tm (None without sensors), the torque, the workspace, the robots' scratch, the law's data.
LoopScratch = namedtuple("LoopScratch", "T Tm tau ws rw cd")


# A robot's compiled form: the PHANToM closed form with parameters p, or the rigid-body arrays
# rb of any tree; the unused field holds a placeholder. Two classes, so that the kind is a type:
# a loop compiled for closed-form robots contains no rigid-body code and the reverse (the
# first compilation of a PHANToM run skips the recursive algorithms: docs/design.md §6).
ClosedForm = namedtuple("ClosedForm", "p rb")
RigidBodyForm = namedtuple("RigidBodyForm", "p rb")


def robot_terms(rob, q, v, T, w, kin):  # pragma: no cover - compiled
    """M, C v, g (and with ``kin`` x, J, J̇ v, ẋ) of the robot ``rob`` into the tuple T.

    The body is chosen by the type of ``rob`` (:data:`ClosedForm` or :data:`RigidBodyForm`;
    None, a robot the run does not have, e.g. no payload-free robot without a rigid payload:
    nothing): in compiled code when a caller is compiled, here when the JIT is disabled.
    """
    _terms_for(type(rob))(rob, q, v, T, w, kin)


def _terms_for(form: Any):
    if form is ClosedForm:
        return _closed_form_terms
    return _no_terms if form in (type(None), types.none) else _rigid_body_terms


def _no_terms(rob, q, v, T, w, kin):  # pragma: no cover - compiled
    return None


def _closed_form_terms(rob, q, v, T, w, kin):  # pragma: no cover - compiled
    M, Cv, g, x, J, Jdv, xd = T
    dynamics(rob.p, q, v, M, Cv, g)
    if kin:
        kinematics(rob.p, q, v, x, J, Jdv, xd)


def _rigid_body_terms(rob, q, v, T, w, kin):  # pragma: no cover - compiled
    if kin:
        rbd_terms(rob.rb, q, v, T, w)
    else:
        rbd_dynamics(rob.rb, q, v, T.M, T.Cv, T.g, w)


@overload(robot_terms, jit_options=dict(INTERNAL, _nrt=False))
def _robot_terms_impl(rob, q, v, T, w, kin):
    return _terms_for(types.none if isinstance(rob, types.NoneType)
                      else getattr(rob, "instance_class", None))


def _unless(absent: type, otherwise: Any = None) -> Any:
    """Decorator: a compiled ``step(bundle, ...)`` that does nothing when ``bundle`` is ``absent``.

    ``absent`` is a bundle class (NoNetwork) or ``type(None)`` (a component the run does not
    have, passed as None); with ``otherwise`` (a compiled function of the same arguments) the
    step is ``otherwise`` for an absent bundle instead of nothing. In compiled code the body is
    chosen by the bundle's type, so a loop compiled for absent bundles contains none of the
    step's code, wherever the bundle comes from (an argument or a field of one); with the JIT
    disabled, by the bundle's class. The dispatching functions are written with the step's
    own argument names (Numba's inliner takes no ``*args``).
    """
    def deco(step: Any) -> Any:
        names = list(inspect.signature(getattr(step, "py_func", step)).parameters)
        args, bundle = ", ".join(names), names[0]
        scope: dict[str, Any] = {"step": step, "absent": absent, "otherwise": otherwise,
                                 "kind_of": _kind_of}
        instead = "    return None\n" if otherwise is None else f"    return otherwise({args})\n"
        chosen = define("chosen", args, f"    if type({bundle}) is not absent:\n"
                        f"        return step({args})\n" + instead, scope)
        scope["present"] = define("present", args, f"    return step({args})\n", scope)
        scope["nothing"] = define("nothing", args, instead, scope)
        typing = define("typing", args, f"    kind = kind_of({bundle})\n"
                        "    return nothing if kind is absent else present\n", scope)
        overload(chosen, inline="always", jit_options=dict(INTERNAL, _nrt=False))(typing)
        chosen.__doc__ = step.__doc__
        return chosen
    return deco


def _kind_of(typ: Any) -> Any:
    """The Python class of a bundle's compiled type (``type(None)`` for None)."""
    if isinstance(typ, types.NoneType):
        return type(None)
    return getattr(typ, "instance_class", None)


@njit(cache=True, _nrt=False, inline="always")
def _row(arr, k, b):  # pragma: no cover - compiled
    """Row (k, b) of a (K | 1, B | 1, d) profile, broadcasting the length-1 axes."""
    return arr[k if arr.shape[0] > 1 else 0, b if arr.shape[1] > 1 else 0]


@njit(cache=True, _nrt=False, **INTERNAL)
def _forces(fo, fx, ks, b, T, ws):  # pragma: no cover - compiled
    """External and internal torques [N·m] and task forces [N] at substep index ks.

    Into the rows V_EXT, V_INTERNAL (torques) and T_F_EXT, T_F_CON (the external and the
    contact force) of ``ws``, at the plant's terms T. ``fx`` = ``fo.fixtures``, an argument
    so that Numba drops the fixture code when it is None.
    """
    x, xd, J = T.x, T.xdot, T.J
    ext, internal, F_ext, F_con = ws.v[V_EXT], ws.v[V_INTERNAL], ws.t[T_F_EXT], ws.t[T_F_CON]
    Fe, Fi = _row(fo.F_ext, ks, b), _row(fo.F_int, ks, b)
    Te, Ti = _row(fo.T_ext, ks, b), _row(fo.T_int, ks, b)
    Fint, F, tmp = ws.t[T_F_INT], ws.t[T_F_FIX], ws.v[V_TMP]
    for i in range(3):
        F_ext[i], F_con[i], Fint[i] = Fe[i], 0.0, Fi[i]
    if fx is not None:
        for j in range(fx.kind.shape[0]):
            if fixture_force((fx.kind[j], fx.a[j], fx.b[j], fx.off[j]), (fx.k[j], fx.d[j]), x,
                             xd, F):
                external = fx.external[j]
                for i in range(3):
                    if external:
                        F_ext[i] += F[i]
                        F_con[i] += F[i]
                    else:
                        Fint[i] += F[i]
    tmatvec(J, F_ext, ext)
    tmatvec(J, Fint, tmp)
    for i in range(ext.shape[0]):
        ext[i] += Te[i]
        internal[i] = tmp[i] + Ti[i]


@njit(cache=True, _nrt=False, **INTERNAL)
def _learned_network(nn, seen, scratch, out, with_std, std):  # pragma: no cover - compiled
    """τ_int ≈ NN(features of [x, ẋ, q, q̇]) [N·m], with ``with_std`` its predictive std [N·m].

    The learned model's own compiled steps (``feature_step``, ``network_step``,
    ``network_std_step``); ``seen`` = (x, ẋ, q, q̇), the state the controller sees;
    ``scratch`` = (xi, xs, h): the features xi (3 per task block, n per joint block) fill the
    n_in inputs of the network, xs the scaled inputs, h the hidden units.
    """
    x, xd, q, v = seen
    xi, xs, h = scratch
    feature_step(nn.features, nn.v0, nn.v0q, x, xd, q, v, xi)
    if with_std and nn.std:
        network_std_step(nn, nn, xi, xs, h, nn.std_work, out, std)
        return
    network_step(nn, xi, xs, h, out)


# a learned τ_int model on [x, ẋ] (or [x, ẋ, q, q̇]): used as compensation and/or logged
# (tau_nn, and tau_ext_hat = tau_hat[sep] − tau_nn when there is an observer)
# features: input blocks by FEATURES index (x, xdot, tanh(xdot / v0): 3 columns each; q, qdot,
# tanh(qdot / v0q): n columns each), v0 [m/s], v0q [rad/s]
# std: the model has a weight posterior, so a logged row also carries its predictive std
# (Sigma = A⁻¹, noise_var σ²_o, the out-of-domain threshold per output, std_work scratch);
# acc: the model carries its training acceleration range acc_bound [rad/s²], checked against
# q̈ estimated at the log rows (period acc_dt [s], filter coefficient acc_alpha)
NetworkArrays = namedtuple("NetworkArrays", "compensate log sep features clip v0 v0q direct "
                                            "x_offset x_gain W1 b1 W2 b2 W_direct y_gain y_offset "
                                            "std Sigma noise_var threshold std_work "
                                            "acc acc_bound acc_alpha acc_dt")
# A run without a learned model gets its network bundle as NoNetwork (the same fields: the
# flags False, the arrays None): a distinct type, for which the loop contains no network code.
_namedtuple: Any = namedtuple  # the same fields as its twin, not literals
NoNetwork = _namedtuple("NoNetwork", NetworkArrays._fields)


@_unless(NoNetwork)
@njit(cache=True, _nrt=False, inline="always")
def learned_signals(nn, k, memory, seen, work, sig, full):  # pragma: no cover - compiled
    """The learned model's signals at the state the controller sees (nothing for NoNetwork).

    ``sig`` = (τ_int, its std, q̈, flags): τ_int ≈ NN [N·m] always; with ``full`` (a log row,
    or every call of the online estimator) its predictive std [N·m], the q̈ [rad/s²] of the
    velocities at sample k (the sensors' :func:`~phantom_ctrl.sensors.filtered_difference`
    at the period ``nn.acc_dt`` [s], ``memory`` = (its last velocities, its filter's state))
    and the flags (3, n) of the domain check (:func:`~phantom_ctrl.learning.domain.
    domain_check`: std above its threshold, |q̈| above the training range, either).
    ``seen`` = (x, ẋ, q, q̇); ``work`` = (xi, xs, h), the features, scaled inputs and hidden
    units.
    """
    tau_nn, std, qdd, flags = sig
    _learned_network(nn, seen, work, tau_nn, full, std)
    if full and nn.acc:
        filtered_difference(nn.acc_alpha, k, nn.acc_dt, seen[3], memory[0], memory[1], qdd)
    if full and nn.std:
        domain_check(std, nn.threshold, qdd, nn.acc_bound, nn.acc, flags)


@_unless(NoNetwork)
@njit(cache=True, _nrt=False, inline="always")
def _log_network(nn, jb, row, b, hat, ws):  # pragma: no cover - compiled
    """The learned model's columns of log row ``row`` of run b (nothing for NoNetwork).

    In :func:`~phantom_ctrl.io.log.network_signals`' order: τ_NN, τ̂_ext = τ̂[sep] − τ_NN
    (with an observer to separate), then with a weight posterior its std and the out-of-domain
    flag, and with the training's acceleration range q̈ and the two flags; ``hat`` the
    observers' estimates (n_obs, n), the network's outputs read from their rows of ``ws``.
    """
    if not nn.log:
        return
    n_obs, n = hat.shape
    nn_out, w = ws.v[V_NN], ws.v
    col = _HAT + n_obs + 1 + (1 if nn.sep >= 0 else 0)
    for i in range(n):
        jb[_HAT + n_obs, row, b, i] = nn_out[i]
        if nn.std:  # tau_nn_std, nn_ood (std above threshold or |q̈| above the range)
            jb[col, row, b, i] = w[V_NN_STD, i]
            jb[col + 1, row, b, i] = w[V_OOD, i]
            if nn.acc:  # qdd_nn, nn_ood_std, nn_ood_acc
                jb[col + 2, row, b, i] = w[V_QDD_NN, i]
                jb[col + 3, row, b, i] = w[V_OOD_STD, i]
                jb[col + 4, row, b, i] = w[V_OOD_ACC, i]
    if nn.sep >= 0:  # tau_ext_hat = tau_hat[sep] − tau_nn
        separate_into(hat[nn.sep], nn_out, jb[_HAT + n_obs + 1, row, b])


@njit(cache=True, _nrt=False, **INTERNAL)
def _log(out, row, b, p, nn, rn, se, ws):
    """One log row with the ground truth τ_int = internal − [τ_fric + ΔM q̈ + ΔS q̇ + Δg].

    Δ is nominal − estimate; with a rigid payload (``rn``, the payload-free robot, is not
    None) the nominal robot is the payload-free one and the payload's torque
    −[(M − M_n) q̈ + (C v − C_n v) + (g − g_n)] counts as external.
    With sensors the estimate is that of the measured state, the actuation error
    τ_applied − τ_cmd is internal too, and the measured (q, v, x, ẋ) close the row.
    ``out`` = (joint block, task block) of the log, ``p`` the period's :data:`LogInput`; the
    plant's torques, q̈, forces and the network's outputs are read from their rows of ``ws``.
    """
    jb, tb = out  # pragma: no cover - compiled
    q, v, T, tau, tau_plant, xr, Mh, hat, Nom, sensed = p
    M, Cv, g, x, J, Jdv, xd = T
    Mn, Cvn, gn, Sh, gh = Nom
    w = ws.v
    qdd, fric, ext, internal = w[V_QDD], w[V_FRIC], w[V_EXT], w[V_INTERNAL]
    F_ext, F_con = ws.t[T_F_EXT], ws.t[T_F_CON]
    n = q.shape[0]
    tau_ext, F_e = ws.v[V_TAU_EXT], ws.t[T_F_LOG]
    for i in range(n):
        tau_ext[i] = ext[i]
    for i in range(3):
        F_e[i] = F_ext[i]
    if rn is not None:  # a rigid payload (Numba drops this code when rn is None)
        payload, F_pay = ws.v[V_PAYLOAD], ws.t[T_F_PAY]
        payload_torque(T, ModelTerms(Mn, Cvn, gn), qdd, payload)
        force_from_torque(J, payload, F_pay, ws.s3, ws.t[T_TMP], ws.lu3)
        for i in range(n):
            tau_ext[i] = tau_ext[i] + payload[i]
        for i in range(3):
            F_e[i] = F_e[i] + F_pay[i]
    n_obs = hat.shape[0]
    tau_int = ws.v[V_RHS]
    internal_truth(internal, tau_plant, tau, fric, qdd, ModelTerms(Mn, Cvn, gn),
                   ModelTerms(Mh, Sh, gh), tau_int)
    for i in range(n):
        jb[J_Q, row, b, i], jb[J_V, row, b, i], jb[J_TAU, row, b, i] = q[i], v[i], tau[i]
        jb[J_EXT, row, b, i], jb[J_INT, row, b, i] = tau_ext[i], tau_int[i]
        jb[J_DIST, row, b, i] = tau_ext[i] + tau_int[i]
        for o in range(n_obs):  # the observers' estimates (n_obs, n)
            jb[_HAT + o, row, b, i] = hat[o, i]
    _log_network(nn, jb, row, b, hat, ws)
    for i in range(3):
        tb[K_X, row, b, i], tb[K_XD, row, b, i], tb[K_XR, row, b, i] = x[i], xd[i], xr[i]
        tb[K_F, row, b, i], tb[K_FC, row, b, i] = F_e[i], F_con[i]
    if se is not None:  # the last two joint and task signals: what the controller saw
        qm, vm, xm, xdm = sensed
        kj, kt = jb.shape[0] - 2, tb.shape[0] - 2
        for i in range(n):
            jb[kj, row, b, i], jb[kj + 1, row, b, i] = qm[i], vm[i]
        for i in range(3):
            tb[kt, row, b, i], tb[kt + 1, row, b, i] = xm[i], xdm[i]


@njit(cache=True, _nrt=False, inline="always")
def _advance(ctx, k, b, p, out, row, ws, rw):
    """Integrate one control period under τ_plant (semi-implicit Euler); log at substep 0.

    ``ctx`` = (pl, rp, rn, fo, nn, se), the loop's plant, robots, forces, network and sensor
    bundles; ``p`` the period's :data:`LogInput` (its q, v advanced in place); a log row
    ``row`` of ``out`` when ``row`` ≥ 0.
    """
    pl, rp, rn, fo, nn, se = ctx  # pragma: no cover - compiled
    q, v, T, tau_plant = p.q, p.v, p.T, p.tau_plant
    w, substeps = ws.v, pl.substeps
    ext, internal, fric, rhs, qdd = w[V_EXT], w[V_INTERNAL], w[V_FRIC], w[V_RHS], w[V_QDD]
    h = pl.dt / substeps
    for s in range(substeps):
        if s > 0:
            robot_terms(rp, q, v, T, rw.plant, True)
        _forces(fo, fo.fixtures, k * substeps + s, b, T, ws)
        stribeck_torque(pl.friction, v, fric)
        acceleration(T, tau_plant, ext, internal, fric, qdd, rhs, ws.lu)
        if s == 0 and row >= 0:  # (rhs is free again: the log's τ_int goes there)
            _log(out, row, b, p, nn, rn, se, ws)
        semi_implicit_euler(q, v, qdd, h)


@njit(cache=True, _nrt=False, **INTERNAL)
def _check(lower, upper, q, v):  # pragma: no cover - compiled
    """Divergence code of a state and the offending joint."""
    n = q.shape[0]
    for i in range(n):
        if not (math.isfinite(q[i]) and math.isfinite(v[i])):
            return NON_FINITE, i
    for i in range(n):
        if q[i] < lower[i] or q[i] > upper[i]:
            return PAST_LIMIT, i
    return OK, 0


@_unless(type(None))
@njit(cache=True, _nrt=False, inline="always")
def _invert(inv, M, out, lu):  # pragma: no cover - compiled
    """M⁻¹ into ``out`` when ``inv`` is True (nothing, and no inversion code, for None)."""
    inverse(M, out, lu)


@njit(cache=True, _nrt=False, inline="always")
def estimation_step(model, ob, k, b, st, seen, ws, rw):  # pragma: no cover - compiled
    """The estimation half's model step at sample k of run b: the estimate, then the observers.

    The nominal terms (M_n, C_n v, g_n), the estimate's Ŝ q̇ = (1 − e) S q̇, ĝ = (1 − e) g and
    M̂, M̂⁻¹ at ``seen`` = (q, q̇, terms), the state the controller sees, then the update of
    every observer in ``ob`` (:func:`~phantom_ctrl.sim.core.kernel_observers.observe`) with the
    previous period's torque in ``st.tau`` (from the second sample on); returns (M_n, C_n v,
    g_n, Ŝ q̇, ĝ, M̂, M̂⁻¹). ``model`` = (pl, es, inv, rn, re) of the period's
    :data:`Estimation`: the nominal robot is the plant, or the payload-free robot rn under a
    rigid payload; the estimate scales the nominal terms (:func:`~phantom_ctrl.model.estimate.
    scale_terms`), or those of its own (perturbed, identified) robot re; M̂ is constant or the
    unscaled M of the robot it scales, inverted when ``inv`` is not None.

    Called by the loop (:func:`run_periods`) and the online estimator. One function, and the
    bundle's fields rather than the bundle: the estimator's step counts references (its
    structure needs Numba's runtime), and each level of inlined function that a bundle is
    handed through counts every array in it again (``benchmarks/bench_estimator.py``).
    """
    pl, es, inv, rn, re = model
    q, v, T = seen
    M, Cv, g = T.M, T.Cv, T.g
    w = ws.v
    Mn, Cvn, gn, Sh, gh = ws.m[M_NOM], w[V_CVN], w[V_GN], w[V_SH], w[V_GH]
    if pl.rigid:
        robot_terms(rn, q, v, Terms(Mn, Cvn, gn, T.x, T.J, T.Jdot_v, T.xdot), rw.nominal, False)
    else:
        Mn, Cvn, gn = M, Cv, g
    Ms, Cs, gs = Mn, Cvn, gn
    if es.own:
        Ms, Cs, gs = ws.m[M_OWN], w[V_CV_OWN], w[V_G_OWN]
        robot_terms(re, q, v, Terms(Ms, Cs, gs, T.x, T.J, T.Jdot_v, T.xdot), rw.estimate, False)
    scale_terms(es, Cs, gs, v, Sh, gh)
    Mh, Ah = es.M_hat, es.A_hat
    if not es.const:
        Mh, Ah = Ms, ws.m[M_INV]
        _invert(inv, Ms, Ah, ws.lu)
    if k > 0 and st.hat.shape[0] > 0:
        n_new = w[V_N_NEW]
        for i in range(q.shape[0]):
            n_new[i] = Sh[i] + gh[i]
        observe(ob, st, b, ObserverSample(q, v, n_new, Ah, Mh, es.const, pl.dt), ws.o, ws.om)
    return Mn, Cvn, gn, Sh, gh, Mh, Ah


@njit(cache=True, _nrt=False, inline="always")
def _unsensed(se, k, b, dt, st, true, seen, robot):  # pragma: no cover - compiled
    return true


@_unless(type(None), otherwise=_unsensed)
@njit(cache=True, _nrt=False, inline="always")
def sensed_state(se, k, b, dt, st, true, seen, robot):  # pragma: no cover - compiled
    """The state the controller sees: ``true`` = (q, q̇, terms) itself without sensors (None).

    With sensors, their model's step (:func:`~phantom_ctrl.sensors.sense`, its memory in run
    b's rows of ``st``) writes the measured (q, q̇) into ``seen``'s rows and the ``robot`` =
    (compiled form, its scratch) their terms into ``seen``'s terms; returns ``seen``.
    """
    q, v, _ = true
    qm, vm, Tm = seen
    sense(se, k, dt, q, v, (st.sn_q[b], st.sn_v[b]), (qm, vm))
    robot_terms(robot[0], qm, vm, Tm, robot[1], True)
    return seen


@njit(cache=True, _nrt=False, inline="always")
def _nominal_as_estimated(se, when, robot, true, ws, nom):  # pragma: no cover - compiled
    return nom


@_unless(type(None), otherwise=_nominal_as_estimated)
@njit(cache=True, _nrt=False, inline="always")
def true_nominal(se, when, robot, true, ws, nom):  # pragma: no cover - compiled
    """The nominal terms (M_n, C_n v, g_n, Ŝ q̇, ĝ) of the log's ground truth: at the true state.

    Without sensors (None) the estimate's ``nom`` (the state it saw is the true one). With
    sensors, the plant's terms at the true state ``true`` = (q, v, T), or, when ``when`` =
    (rigid, logging) says the plant carries a rigid payload, the payload-free ``robot`` =
    (compiled form, scratch)'s, computed at log rows into their rows of ``ws``; Ŝ q̇ and ĝ
    stay the estimate's.
    """
    (rigid, logging), (q, v, T), Sh, gh = when, true, nom[3], nom[4]
    if not rigid:
        return (T.M, T.Cv, T.g, Sh, gh)
    w = ws.v
    if logging:
        truth = Terms(ws.m[M_NOM_TRUE], w[V_CVN_TRUE], w[V_GN_TRUE], T.x, T.J, T.Jdot_v, T.xdot)
        robot_terms(robot[0], q, v, truth, robot[1], False)
    return (ws.m[M_NOM_TRUE], w[V_CVN_TRUE], w[V_GN_TRUE], Sh, gh)


@njit(cache=True, _nrt=False, inline="always")
def _unactuated(se, b, k, st, tau, out):  # pragma: no cover - compiled
    for i in range(tau.shape[0]):
        out[i] = tau[i]


@_unless(type(None), otherwise=_unactuated)
@njit(cache=True, _nrt=False, inline="always")
def applied_torque(se, b, k, st, tau, out):  # pragma: no cover - compiled
    """The torque [N·m] the plant gets for the command ``tau``, into ``out``.

    ``tau`` itself without sensors (None); with sensors, their model's actuation (the
    built-in's error and delay: :func:`~phantom_ctrl.sensors.actuate`, its buffer in run b's
    rows of ``st``).
    """
    actuate(se, b, k, tau, st.sn_buf[b], out)


def loop_workspace(nn, n):
    """The loop's scratch (:data:`Workspace`), allocated in Python (nothing to compile)."""
    e = np.empty
    # xi holds the network's n_in features (3 per task block, n per joint block; lowering
    # checks that they add up to n_in)
    n_h, n_in = (1, 1) if nn.W1 is None else nn.W1.shape  # (NoNetwork: no weights)
    return Workspace(e((N_V, n)), e((N_T, 3)), e((N_M, n, n)), e((3, n)), e((n, 2 * n + 1)),
                     e((3, 7)), e((3, 3)), e((12, n)), e((10, 2 * n, 2 * n + 1)), e(n_in), e(n_in),
                     e(n_h))


def terms_arrays(n):
    """Empty :data:`Terms` of an n-joint robot, to be filled by :func:`robot_terms`."""
    e = np.empty
    return Terms(e((n, n)), e(n), e(n), e(3), e((3, n)), e(3), e(3))


def scratch(nn, n, rp, rn, re, sensed=True, law=None):
    """The scratch of one thread of :func:`run_periods`: a :data:`LoopScratch`, reusable.

    ``cd`` is the data of the controller's compiled law ``law`` (None without one).

    Tm (the terms of the measured state) is None unless ``sensed``.

    Allocated in Python: a compiled allocator lengthens the first compilation (docs/design.md
    §6).
    """
    T = terms_arrays(n)
    Tm = terms_arrays(n) if sensed else None
    robots = (workspace(r.rb) if r is not None else None for r in (rp, rn, re))
    cd = None if law is None else law_data(law, n)
    return LoopScratch(T, Tm, np.empty(n), loop_workspace(nn, n), RobotWork(*robots), cd)


@njit(cache=True, _nrt=False, nogil=True, error_model="numpy", no_cfunc_wrapper=True)
def run_periods(periods, runs, m, st, out, sc):  # pragma: no cover - compiled
    """Advance the runs [b0, b1) = ``runs`` through the periods [k0, k1) = ``periods``.

    ``m`` is the :data:`LoopModel` (the components, None for one the run does not have),
    ``st`` the runs' state (updated in place), ``out`` the :data:`LoopOutput` (the log's
    blocks, every ``log_every``-th period, and the divergence codes ``status``), ``sc`` one
    thread's :data:`LoopScratch`. The inner loop's body is one control period of run b:
    sense, estimate and observe (:func:`estimation_step`), the learned model
    (:func:`learned_signals`), control (the controller's compiled law, :mod:`phantom_ctrl.
    controllers.base`), compensation and saturation, actuation, the plant and the log
    (:func:`_advance`). The plant's terms T are those of the true state; with sensors, the
    controller, the observers, the estimate and the network work on Tm, the terms of the
    measured state. The period is written here rather than as a function inlined into the
    loop: Numba inlines by copying the callee's whole code, which for the period (with
    everything it inlines) lengthened the first compilation (docs/design.md §6). An absent
    component's code is dropped at compilation by the type of its field (the steps above
    dispatch on it), so the loop has one signature of six bundles.

    Runs only touch their own rows of the state, log and status arrays, and the GIL is
    released, so disjoint run ranges can advance in parallel threads, each with its own
    :func:`scratch`. Compiled with Numba's runtime (reference counting of arrays) switched
    off: nothing here allocates, and at 1 kHz the counting of every array passed or sliced
    dominated the period. Called from Python directly, not through a wrapper that allocates
    the scratch: every compiled level above the period loop would optimise the whole loop
    again (docs/design.md §6).
    """
    k0, k1 = periods
    p, ct, fo, ref = m.est, m.ct, m.fo, m.ref
    pl, rp, rn, nn, se = p.pl, p.rp, p.rn, p.nn, p.se
    jb, tb, log_every, status = out.jb, out.tb, out.log_every, out.status
    T, tau, ws, rw = sc.T, sc.tau, sc.ws, sc.rw
    n, w = tau.shape[0], ws.v
    for b in range(runs[0], runs[1]):
        if status[b, 0] != OK:
            continue
        q, v, hats, tau_cmd = st.q[b], st.v[b], st.hat[:, b], st.tau[b]
        for k in range(k0, k1):
            robot_terms(rp, q, v, T, rw.plant, True)
            logging = k % log_every == 0
            qm, vm, Tc = sensed_state(se, k, b, pl.dt, st, (q, v, T), (w[V_QM], w[V_VM], sc.Tm),
                                      (rp, rw.plant))
            Mn, Cvn, gn, Sh, gh, Mh, Ah = estimation_step((pl, p.es, p.inv, rn, p.re), p.ob, k, b,
                                                          st, (qm, vm, Tc), ws, rw)
            Nom = true_nominal(se, (pl.rigid, logging), (rn, rw.nominal), (q, v, T), ws,
                               (Mn, Cvn, gn, Sh, gh))
            learned, nn_out, full = nn.compensate, w[V_NN], logging and nn.log
            x, xd = Tc.x, Tc.xdot
            if learned or full:
                learned_signals(nn, k // log_every, (st.nn_v[b], st.nn_a[b]), (x, xd, qm, vm),
                                (ws.xi, ws.xs, ws.h),
                                (nn_out, w[V_NN_STD], w[V_QDD_NN], w[V_OOD_STD:V_OOD + 1]), full)
            xr = _row(ref.x, k, b)
            control_law(ct.law, sc.cd, ControlInput(
                qm, vm, st.home[b], x, xd, Tc.J, Tc.Jdot_v, Mh, Ah, Sh, gh, xr, _row(ref.xd, k, b),
                _row(ref.xdd, k, b)), tau)
            comp, saturate, limit = p.ob.comp, ct.saturate, ct.limit
            bad = -1
            for i in range(n):
                if not math.isfinite(tau[i]):
                    bad = i
                    break
                if comp >= 0:
                    tau[i] -= hats[comp, i]
                elif learned:
                    tau[i] -= nn_out[i]
                if saturate:
                    tau[i] = min(max(tau[i], -limit[i]), limit[i])
                tau_cmd[i] = tau[i]  # what the observers are given next period
            if bad >= 0:
                status[b, 0], status[b, 1], status[b, 2] = TORQUE_NON_FINITE, k, bad
                break
            tau_plant = w[V_TAU_PLANT]
            applied_torque(se, b, k, st, tau, tau_plant)
            _advance((pl, rp, rn, fo, nn, se), k, b,
                     LogInput(q, v, T, tau, tau_plant, xr, Mh, hats, Nom, (qm, vm, Tc.x, Tc.xdot)),
                     (jb, tb), k // log_every if logging else -1, ws, rw)
            code, joint = _check(pl.lower, pl.upper, q, v)
            if code != OK:
                status[b, 0], status[b, 1], status[b, 2] = code, k, joint
                break
