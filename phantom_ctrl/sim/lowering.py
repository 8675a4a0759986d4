"""Which simulations have a compiled form, and their observer and disturbances as arrays.

:func:`unsupported_reason` names the first component of a
:class:`~phantom_ctrl.sim.engine.Simulation` that the compiled loop cannot run (None if it can
run all of them); :func:`lower_observer` and :func:`lower_disturbances` turn the supported
components into the plain arrays the kernel takes. See :mod:`phantom_ctrl.sim.compiled`.
"""

from __future__ import annotations

import importlib.util
from collections import namedtuple
from collections.abc import Sequence
from typing import Any

import numpy as np

from phantom_ctrl.controllers.compensation import (
    LearnedCompensation,
    NoCompensation,
    ObserverCompensation,
)
from phantom_ctrl.controllers.impedance import ImpedanceController
from phantom_ctrl.controllers.pd_gravity import PDGravityController
from phantom_ctrl.disturbances.fourier_force import FourierForce
from phantom_ctrl.disturbances.human import HumanForce
from phantom_ctrl.disturbances.joint_torque import JointTorque
from phantom_ctrl.disturbances.payload import PayloadWeight
from phantom_ctrl.disturbances.virtual_fixture import Box, HalfSpace
from phantom_ctrl.errors import ModelError, ShapeError
from phantom_ctrl.learning.bayesian import BayesianMLPRegressor
from phantom_ctrl.learning.features import FEATURES, FeatureRegressor
from phantom_ctrl.model.friction import StribeckFriction
from phantom_ctrl.observers.dkf import DisturbanceKalmanFilter
from phantom_ctrl.observers.eso import ExtendedStateObserver, PositionExtendedStateObserver
from phantom_ctrl.observers.gmo import GeneralizedMomentumObserver
from phantom_ctrl.observers.ndob import NonlinearDisturbanceObserver, check_explicit_stable
from phantom_ctrl.sim.kernel_observers import DKF, ESO, ESO_POSITION, GMO, NDOB

__all__ = ["unsupported_reason", "closed_form", "closed_forms", "lower_observers",
           "lower_disturbances", "lower_network", "initial_state", "ClosedForms", "ObserverSet",
           "ForceArrays", "RunState", "NetworkArrays"]

# slot[kind] = row of the observer's estimate in ``hat`` (−1: absent); comp = row compensated
ObserverSet = namedtuple("ObserverSet", "slot comp nd_explicit nd_Y nd_A nd_L nd_W gm_a gm_M "
                         "es_Phi es_Gamma es_gain es_A es_M ep_Phi ep_Gamma ep_gain ep_A ep_M "
                         "dk_A dk_F dk_Q dk_R dk_r")
RunState = namedtuple("RunState", "q v tau n hat nd_z nd_p gm_v es_z ep_z dk_x dk_P")
# a learned τ_int model on [x, ẋ]: used as compensation and/or logged (tau_nn, and
# tau_ext_hat = tau_hat[sep] − tau_nn when there is an observer)
# features: input blocks by FEATURES index (x, xdot, tanh(xdot / v0)), 3 columns each
NetworkArrays = namedtuple("NetworkArrays", "compensate log sep features v0 direct x_offset "
                                            "x_gain W1 b1 W2 b2 W_direct y_gain y_offset")
# fixtures: kind 0 half-space (fx_a = unit normal, fx_off = p·n), kind 1 box (fx_a, fx_b = corners)
ForceArrays = namedtuple("ForceArrays", "F_ext F_int T_ext T_int fx_kind fx_a fx_b fx_off "
                                        "fx_k fx_d fx_external")
# PhantomAnalyticModel of the plant, the payload-free robot and the estimate's own robot
ClosedForms = namedtuple("ClosedForms", "plant nominal estimate")
_TIME_FORCES = (PayloadWeight, FourierForce, HumanForce)
_LOWERED = _TIME_FORCES + (JointTorque, HalfSpace, Box)


def closed_forms(sim: Any) -> ClosedForms:
    """The closed forms of the plant, the payload-free robot and the estimate's own robot.

    A variant model (rigid payload, perturbed or identified estimate) is fitted once here;
    an absent model, or one that does not follow the Phantom closed form, is None.
    """
    from phantom_ctrl.model.phantom_analytic import PhantomAnalyticModel

    rigid = sim.nominal is not None
    plant = (closed_form(sim.plant) if rigid
             else sim.plant if isinstance(sim.plant, PhantomAnalyticModel) else None)
    nominal = closed_form(sim.nominal) if rigid else plant
    own = sim.estimate.robot
    return ClosedForms(plant, nominal, None if own is None else closed_form(own))


def unsupported_reason(sim: Any, forms: ClosedForms | None = None) -> str | None:
    """Why ``sim`` cannot run on the compiled loop, or None if it can."""
    if importlib.util.find_spec("numba") is None:
        return "numba is not installed"
    forms = closed_forms(sim) if forms is None else forms
    rigid = sim.nominal is not None
    checks = (
        (not rigid and forms.plant is None,
         "the robot is not the closed-form Phantom (set robot.backend: analytic)"),
        (rigid and (forms.plant is None or forms.nominal is None),
         "the robot with its rigid payload does not follow the Phantom closed form"),
        (sim.settings.integrator != "semi_implicit_euler", "only semi-implicit Euler is compiled"),
        (sim.estimate.M_hat is None,
         "only a constant M_hat is compiled (estimate.mass_matrix)"),
        (sim.estimate.robot is not None and forms.estimate is None,
         "the estimate robot does not follow the Phantom closed form"),
        (sim.friction is not None and type(sim.friction) is not StribeckFriction,
         "friction must be StribeckFriction"),
    )
    for failed, why in checks:
        if failed:
            return why
    return (_controller_reason(sim) or _observer_reason(sim) or _disturbance_reason(sim)
            or _network_reason(sim))


def closed_form(robot: Any) -> Any:
    """The robot as a PhantomAnalyticModel (fitted and verified), or None if it is not one."""
    from phantom_ctrl.model.phantom_analytic import PhantomAnalyticModel

    if isinstance(robot, PhantomAnalyticModel):
        return robot
    try:
        return PhantomAnalyticModel(robot)
    except ModelError:
        return None


def _controller_reason(sim: Any) -> str | None:
    c = sim.controller
    if type(c) is ImpedanceController:
        return None if c.null_space is None else "the null-space posture term is not compiled"
    if type(c) is PDGravityController:
        return None
    return f"controller {type(c).__name__} is not compiled"


def _observer_reason(sim: Any) -> str | None:
    for name, o in sim.observers.items():
        if type(o) not in _OBSERVERS:
            return f"observer {name!r} ({type(o).__name__}) is not compiled"
    comp = sim.compensation
    if type(comp) in (NoCompensation, LearnedCompensation) or (
        type(comp) is ObserverCompensation and comp.observer in sim.observers
    ):
        return None
    return f"compensation {type(comp).__name__} is not compiled"


def _learned_models(sim: Any) -> list[Any]:
    """The learned τ_int models the run evaluates (compensation, logged residual)."""
    models = [sim.residual_model] if sim.residual_model is not None else []
    if type(sim.compensation) is LearnedCompensation:
        models.append(sim.compensation.model)
    return models


def _network_and_features(model: Any) -> tuple[Any, tuple[str, ...], float]:
    """The inner network of a (feature-wrapped) model, its input features and v0 [m/s]."""
    if type(model) is FeatureRegressor and hasattr(model, "estimator_"):
        return model.estimator_, tuple(model.features), float(model.velocity_scale)
    return model, ("x", "xdot"), 1.0


def _network_reason(sim: Any) -> str | None:
    models = _learned_models(sim)
    if len({id(m) for m in models}) > 1:
        return "two different learned models are evaluated in Python"
    for model in models[:1]:
        m, features, _ = _network_and_features(model)
        if not isinstance(m, BayesianMLPRegressor) or not hasattr(m, "_w"):
            return (f"the learned model {type(m).__name__} is evaluated in Python (only the "
                    "fitted fNN/cNN of phantom_ctrl.learning are compiled)")
        if m.n_features_in_ != 3 * len(features) or m.n_outputs_ != 3 or m._y_1d:
            return "the learned model does not map its [x, ẋ] features to τ_int (3)"
    return None


def lower_network(sim: Any) -> Any:
    """The learned model as NetworkArrays (zeros when there is none)."""
    models = _learned_models(sim)
    compensate = type(sim.compensation) is LearnedCompensation
    log = sim.residual_model is not None
    names = list(sim.observers)
    sep = (names.index(sim.separation_observer or names[0]) if log and names else -1)
    if not models:
        z = np.zeros
        return NetworkArrays(False, False, -1, np.zeros(2, dtype=np.int64), 1.0, False, z(6),
                             z(6), z((1, 6)), z(1), z((3, 1)), z(3), z((3, 6)), z(3), z(3))
    inner, features, v0 = _network_and_features(models[0])
    net = inner.tanh_network()
    codes = np.array([FEATURES.index(f) for f in features], dtype=np.int64)
    direct = net.W_direct is not None
    return NetworkArrays(compensate, log, sep, codes, v0, direct, net.x_offset, net.x_gain,
                         net.W1, net.b1, net.W2, net.b2,
                         net.W_direct if direct else np.zeros((3, net.W1.shape[1])),
                         net.y_gain, net.y_offset)


def _disturbance_reason(sim: Any) -> str | None:
    for d in sim.disturbances:
        if type(d) not in _LOWERED:
            return f"disturbance {type(d).__name__} is not compiled"
        if type(d) is JointTorque and d.constant is None:
            return "a joint torque given as a function is evaluated in Python"
    return None


def lower_observers(sim: Any, M_hat: np.ndarray) -> tuple[Any, tuple[str, ...]]:
    """The observers as an ObserverSet (absent ones as zeros), with their logged names."""
    dt, fields = sim.settings.dt, dict(_ABSENT)
    slot = np.full(5, -1, dtype=np.int64)
    A = np.linalg.inv(M_hat)
    for i, o in enumerate(sim.observers.values()):
        kind = _OBSERVERS[type(o)]
        slot[kind] = i
        fields.update(_LOWER[kind](o, A, M_hat, dt))
    comp = sim.compensation
    index = list(sim.observers).index(comp.observer) if type(comp) is ObserverCompensation else -1
    names = tuple(f"tau_hat_{name}" for name in sim.observers)
    return ObserverSet(slot=slot, comp=index, **fields), names


def _ndob(o: Any, A: np.ndarray, M_hat: np.ndarray, dt: float) -> dict:
    A = np.linalg.inv(o.M_hat) if o.M_hat is not None else A
    L = o.Y @ A
    if o.method == "explicit":
        check_explicit_stable(L, dt)
    return dict(nd_explicit=o.method == "explicit", nd_Y=o.Y, nd_A=A, nd_L=L,
                nd_W=np.linalg.inv(np.eye(3) + dt * L))


def _gmo(o: Any, A: np.ndarray, M_hat: np.ndarray, dt: float) -> dict:
    return dict(gm_a=o.discrete_pole(dt), gm_M=M_hat)


def _eso(o: Any, A: np.ndarray, M_hat: np.ndarray, dt: float) -> dict:
    Phi, Gamma, gain = o.discrete_model(dt)
    pre = "es" if o.order == 2 else "ep"
    return {f"{pre}_Phi": Phi, f"{pre}_Gamma": Gamma, f"{pre}_gain": gain, f"{pre}_A": A,
            f"{pre}_M": M_hat}


def _dkf(o: Any, A: np.ndarray, M_hat: np.ndarray, dt: float) -> dict:
    F, Q, R = o.discrete_model(A, M_hat, dt)
    return dict(dk_A=A, dk_F=F, dk_Q=Q, dk_R=R, dk_r=np.asarray(o.r, dtype=float))


_OBSERVERS = {NonlinearDisturbanceObserver: NDOB, GeneralizedMomentumObserver: GMO,
              ExtendedStateObserver: ESO, PositionExtendedStateObserver: ESO_POSITION,
              DisturbanceKalmanFilter: DKF}
_LOWER = {NDOB: _ndob, GMO: _gmo, ESO: _eso, ESO_POSITION: _eso, DKF: _dkf}
_Z3, _Z6 = np.zeros((3, 3)), np.zeros((6, 6))
_ABSENT = dict(
    nd_explicit=True, nd_Y=_Z3, nd_A=_Z3, nd_L=_Z3, nd_W=_Z3, gm_a=np.zeros(3), gm_M=_Z3,
    es_Phi=np.zeros((2, 2)), es_Gamma=np.zeros(2), es_gain=np.zeros((3, 2)), es_A=_Z3,
    es_M=_Z3, ep_Phi=_Z3, ep_Gamma=np.zeros(3), ep_gain=_Z3, ep_A=_Z3, ep_M=_Z3,
    dk_A=_Z3, dk_F=_Z6, dk_Q=_Z6, dk_R=_Z3, dk_r=np.zeros(3),
)


def initial_state(
    forms: ClosedForms, q: np.ndarray, v: np.ndarray, k_est: float, ob: Any, n_obs: int
) -> Any:
    """Run state at t = 0 as each observer's ``reset`` sets it (every estimate zero)."""
    B = q.shape[0]
    source = forms.estimate or forms.nominal  # the robot whose terms the estimate scales
    terms = source.terms(q, v)
    p = v @ ob.nd_Y.T
    es_z, ep_z = np.zeros((B, 3, 2)), np.zeros((B, 3, 3))
    es_z[..., 0], ep_z[..., 0], ep_z[..., 1] = v, q, v
    dk_x = np.concatenate([v, np.zeros_like(v)], axis=1)
    dk_P = np.zeros((B, 6, 6))
    dk_P[:, :3, :3] = np.diag(ob.dk_r)
    return RunState(
        q=q.copy(), v=v.copy(), tau=np.zeros_like(q), n=k_est * terms.Cv + k_est * terms.g,
        hat=np.zeros((n_obs, B, 3)), nd_z=-p, nd_p=p, gm_v=v.copy(),
        es_z=es_z, ep_z=ep_z, dk_x=dk_x, dk_P=dk_P,
    )


def _profile(arrays: list[np.ndarray], B: int) -> np.ndarray:
    """Sum of (KS | 1, B | 1, 3) profiles, keeping length-1 axes where all agree."""
    if not arrays:
        return np.zeros((1, 1, 3))
    for a in arrays:
        if a.shape[1] not in (1, B) or a.shape[2] != 3:
            raise ShapeError(f"a disturbance gives {a.shape[1]} runs of {a.shape[2]} values; "
                             f"the simulation has {B} runs of 3")
    shape = np.broadcast_shapes(*(a.shape for a in arrays))
    out = np.zeros(shape)
    for a in arrays:
        out += a
    return np.ascontiguousarray(out)


def _time_force(d: Any, ts: np.ndarray) -> np.ndarray:
    """A time-only task force at the substep times, shape (KS, 1 | B, 3) [N]."""
    if type(d) is PayloadWeight:
        F = np.where((ts >= d.start_time)[:, None], d.force[None], 0.0)
    else:
        F = d.force(ts)
    return F[:, None] if F.ndim == 2 else F


def lower_disturbances(disturbances: Sequence[Any], K: int, B: int, settings: Any) -> Any:
    """Time-only sources sampled at the substep times t_k + s·h; fixtures as parameters."""
    S, dt = settings.substeps, settings.dt
    ts = (np.arange(K)[:, None] * dt + np.arange(S)[None] * (dt / S)).reshape(-1)
    F: dict[bool, list[np.ndarray]] = {True: [], False: []}
    T: dict[bool, list[np.ndarray]] = {True: [], False: []}
    fixtures = [d for d in disturbances if type(d) in (HalfSpace, Box)]
    for d in disturbances:
        if type(d) in _TIME_FORCES:
            F[d.external].append(_time_force(d, ts))
        elif type(d) is JointTorque:
            c = d.constant
            assert c is not None  # unsupported_reason rejected torque functions
            T[d.external].append(c.reshape(1, -1 if c.ndim == 2 else 1, c.shape[-1]))
    nf = len(fixtures)
    fx_a, fx_b, fx_off = np.zeros((nf, 3)), np.zeros((nf, 3)), np.zeros(nf)
    for j, f in enumerate(fixtures):
        if type(f) is HalfSpace:
            fx_a[j], fx_off[j] = f.normal, float(f.point @ f.normal)
        else:
            fx_a[j], fx_b[j] = f.lower, f.upper
    return ForceArrays(
        _profile(F[True], B), _profile(F[False], B), _profile(T[True], B), _profile(T[False], B),
        np.array([int(type(f) is Box) for f in fixtures], dtype=np.int64), fx_a, fx_b, fx_off,
        np.array([f.stiffness for f in fixtures], dtype=float),
        np.array([f.damping for f in fixtures], dtype=float),
        np.array([f.external for f in fixtures], dtype=np.bool_),
    )
