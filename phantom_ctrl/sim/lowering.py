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

from phantom_ctrl.controllers.compensation import NoCompensation, ObserverCompensation
from phantom_ctrl.controllers.impedance import ImpedanceController
from phantom_ctrl.controllers.pd_gravity import PDGravityController
from phantom_ctrl.disturbances.fourier_force import FourierForce
from phantom_ctrl.disturbances.human import HumanForce
from phantom_ctrl.disturbances.joint_torque import JointTorque
from phantom_ctrl.disturbances.payload import PayloadWeight
from phantom_ctrl.disturbances.virtual_fixture import Box, HalfSpace
from phantom_ctrl.errors import ShapeError
from phantom_ctrl.model.friction import StribeckFriction
from phantom_ctrl.observers.ndob import NonlinearDisturbanceObserver, check_explicit_stable

__all__ = ["unsupported_reason", "lower_observer", "lower_disturbances",
           "ObserverArrays", "ForceArrays"]

ObserverArrays = namedtuple("ObserverArrays", "kind explicit Y A L W compensate")
# fixtures: kind 0 half-space (fx_a = unit normal, fx_off = p·n), kind 1 box (fx_a, fx_b = corners)
ForceArrays = namedtuple("ForceArrays", "F_ext F_int T_ext T_int fx_kind fx_a fx_b fx_off "
                                        "fx_k fx_d fx_external")
_TIME_FORCES = (PayloadWeight, FourierForce, HumanForce)
_LOWERED = _TIME_FORCES + (JointTorque, HalfSpace, Box)


def unsupported_reason(sim: Any) -> str | None:
    """Why ``sim`` cannot run on the compiled loop, or None if it can."""
    from phantom_ctrl.model.phantom_analytic import PhantomAnalyticModel

    checks = (
        (importlib.util.find_spec("numba") is None, "numba is not installed"),
        (sim.nominal is not None, "a rigid payload changes the plant model"),
        (not isinstance(sim.plant, PhantomAnalyticModel),
         "the robot is not the closed-form Phantom (set robot.backend: analytic)"),
        (sim.settings.integrator != "semi_implicit_euler", "only semi-implicit Euler is compiled"),
        (sim.estimate.robot is not None or sim.estimate.M_hat is None,
         "only the scaled estimate with a constant M_hat is compiled"),
        (sim.residual_model is not None, "a learned model is evaluated in Python"),
        (sim.friction is not None and type(sim.friction) is not StribeckFriction,
         "friction must be StribeckFriction"),
    )
    for failed, why in checks:
        if failed:
            return why
    return _controller_reason(sim) or _observer_reason(sim) or _disturbance_reason(sim)


def _controller_reason(sim: Any) -> str | None:
    c = sim.controller
    if type(c) is ImpedanceController:
        return None if c.null_space is None else "the null-space posture term is not compiled"
    if type(c) is PDGravityController:
        return None
    return f"controller {type(c).__name__} is not compiled"


def _observer_reason(sim: Any) -> str | None:
    obs = dict(sim.observers)
    if len(obs) > 1:
        return "only one observer is compiled"
    if obs and type(next(iter(obs.values()))) is not NonlinearDisturbanceObserver:
        return f"observer {next(iter(obs))!r} is not compiled (only the NDOB)"
    comp = sim.compensation
    if type(comp) is NoCompensation or (
        type(comp) is ObserverCompensation and comp.observer in obs
    ):
        return None
    return f"compensation {type(comp).__name__} is not compiled"


def _disturbance_reason(sim: Any) -> str | None:
    for d in sim.disturbances:
        if type(d) not in _LOWERED:
            return f"disturbance {type(d).__name__} is not compiled"
        if type(d) is JointTorque and d.constant is None:
            return "a joint torque given as a function is evaluated in Python"
    return None


def lower_observer(sim: Any, M_hat: np.ndarray) -> tuple[ObserverArrays, tuple[str, ...]]:
    """The NDOB (or none) as arrays, with the names of the logged estimates."""
    if not sim.observers:
        zero = np.zeros((3, 3))
        return ObserverArrays(0, True, zero, zero, zero, zero, False), ()
    (name, o), = sim.observers.items()
    dt = sim.settings.dt
    A = np.linalg.inv(o.M_hat if o.M_hat is not None else M_hat)
    L = o.Y @ A
    if o.method == "explicit":
        check_explicit_stable(L, dt)
    W = np.linalg.inv(np.eye(3) + dt * L)
    compensate = type(sim.compensation) is ObserverCompensation
    return ObserverArrays(1, o.method == "explicit", o.Y, A, L, W, compensate), (
        f"tau_hat_{name}",)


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
    F = {True: [], False: []}
    T = {True: [], False: []}
    fixtures = [d for d in disturbances if type(d) in (HalfSpace, Box)]
    for d in disturbances:
        if type(d) in _TIME_FORCES:
            F[d.external].append(_time_force(d, ts))
        elif type(d) is JointTorque:
            c = d.constant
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
