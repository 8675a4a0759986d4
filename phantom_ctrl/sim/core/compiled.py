"""Lowering a :class:`~phantom_ctrl.sim.engine.Simulation` to the compiled loop, and running it.

``sim.engine: auto`` (the default) runs a simulation on the compiled loop of
:mod:`phantom_ctrl.sim.core.kernel` when every component has a compiled form, and on the NumPy
engine otherwise; ``compiled`` insists (a ConfigError names the component that has none);
``numpy`` never compiles. The compiled loop covers the closed loop on any robot:

* plant and estimate: compiled rigid-body terms of any tree of revolute and prismatic joints
  (``robot.backend: compiled``, the default for every robot but the PHANToM preset, checked
  against Pinocchio at load) or the PHANToM closed form (``analytic``), also carrying a rigid
  payload; the paper's scaled estimate (Ŝ = (1 − e)S, ĝ = (1 − e)g) of the plant or of its
  own (perturbed, identified) robot, with a constant M̂ or M̂(q) (``estimate.mass_matrix:
  null``); Stribeck friction; semi-implicit Euler with any number of substeps; saturation;
* controller: impedance (Eq. 3, with the null-space posture term and the damped
  least-squares J⁻¹ of a non-square J) or PD with gravity compensation (Eq. 4);
* observers: any of NDOB (Eq. 7, explicit or implicit), GMO, ESO (velocity or position), DKF
  and SMO side by side (every registered class with a compiled form:
  :mod:`phantom_ctrl.sim.core.kernel_observers`);
* compensation: none, one observer's estimate, or the learned fNN / cNN of
  :mod:`phantom_ctrl.learning` (``BayesianMLPRegressor``, ``CascadeForwardRegressor``) on
  [x, ẋ] or on the features of a ``FeatureRegressor`` (x, ẋ, tanh(ẋ / v0), q, q̇,
  tanh(q̇ / v0_joint) of the state the controller sees), which can also be logged as
  ``tau_nn`` / ``tau_ext_hat``;
* disturbances: payload weight, Fourier force (Eq. 8), human force profile, constant joint
  torque (all sampled over the horizon at the substep times beforehand), half-space and box
  virtual fixtures (evaluated in the loop on the true state).

Anything else — ``robot.backend: pinocchio`` (every term on Pinocchio, unless ``sim.engine:
compiled`` insists), other regressors (scikit-learn pipelines, NARX), RK4, the GMO's
Christoffel form — runs on NumPy. Both engines evaluate the same expressions in the same
order; they differ by round-off only (libm vs NumPy transcendental functions, the solves),
see ``tests/sim/test_compiled.py``.
"""

from __future__ import annotations

import os
from collections import namedtuple
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from contextlib import nullcontext
from typing import Any

import numpy as np

from phantom_ctrl.controllers.base import cacheable, uncached
from phantom_ctrl.errors import ConfigError, DivergenceError
from phantom_ctrl.io.log import (
    JOINT_SIGNALS,
    SENSED_JOINT_SIGNALS,
    SENSED_TASK_SIGNALS,
    TASK_SIGNALS,
    RunLog,
    network_signals,
)
from phantom_ctrl.jit import compile_level, flag
from phantom_ctrl.model.friction import StribeckFriction
from phantom_ctrl.sensors import initial_sensor_state, is_sensed
from phantom_ctrl.sim.core.lowering import (
    RobotForms,
    initial_state,
    is_builtin_layout,
    lower_disturbances,
    lower_network,
    lower_observers,
    robot_forms,
    unsupported_reason,
)
from phantom_ctrl.sim.reference import task_reference

__all__ = ["run_compiled", "unsupported_reason", "plant_arrays", "estimate_arrays", "uniform",
           "CHUNK_PERIODS"]

CHUNK_PERIODS = 1000  # periods per kernel call: the progress bar moves once per simulated s

# the plant's settings; its robot and the payload-free robot's are separate compiled forms
PlantArrays = namedtuple("PlantArrays", "rigid dt substeps friction lower upper")
# k = 1 − e; const: M̂ is the constant M_hat (A_hat = M̂⁻¹), else the M of the robot it scales;
# rob: the estimate's own robot (perturbed, identified) if ``own``. Whether the loop inverts a
# varying M̂ every period (the observers or the null-space term use M̂⁻¹) is an argument of
# its own, True or None: None makes Numba drop the inverse's code.
# fric: the estimate's identified joint friction (viscous f_v, Coulomb f_c with the smooth
# sign's ε f_eps, 0 = sign; offset f_o), added to Ŝq̇ and ĝ; False: the arrays are zeros
EstimateArrays = namedtuple("EstimateArrays", "k const M_hat A_hat own fric f_v f_c f_o f_eps")
# the controller: the torque limits [N·m] and whether they saturate, and its compiled law's
# model (its type selects the law's step: phantom_ctrl.controllers.base)
ControlArrays = namedtuple("ControlArrays", "saturate limit law")
ReferenceArrays = namedtuple("ReferenceArrays", "x xd xdd")


def plant_arrays(sim: Any, forms: RobotForms) -> PlantArrays:
    """The plant's settings, friction and divergence bounds as the loop's bundle."""
    s, f, robot = sim.settings, sim.friction, sim.plant
    friction = f.arrays() if f is not None else StribeckFriction.none(robot.nv)
    return PlantArrays(sim.nominal is not None, float(s.dt), int(s.substeps), friction,
                       robot.q_lower - s.divergence_margin, robot.q_upper + s.divergence_margin)


def _control(sim: Any) -> ControlArrays:
    """The controller as the loop's bundle: its torque limits and its compiled law's model."""
    ct = ControlArrays(bool(sim.settings.saturate),
                       np.asarray(sim.plant.effort_limit, dtype=float),
                       sim.controller.compiled_law(sim.plant.nv))
    return ct


def _compact(a: np.ndarray) -> np.ndarray:
    """A (K, B, 3) reference as a contiguous array, keeping a broadcast run axis at length 1."""
    if a.shape[1] > 1 and a.strides[1] == 0:
        a = a[:, :1]
    return np.ascontiguousarray(a, dtype=float)


def _fix(value: Any) -> Any:
    if isinstance(value, tuple) and hasattr(value, "_fields"):
        return uniform(value)
    if isinstance(value, np.ndarray):
        dtype = value.dtype if value.dtype in (np.bool_, np.int64) else np.float64
        return np.array(value, dtype=dtype, order="C", copy=True)
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if value is None or isinstance(value, tuple):  # a type-level choice, e.g. ob.slot
        return None if value is None else tuple(_fix(v) for v in value)
    return float(value)


def uniform(bundle: Any) -> Any:
    """The bundle with one type per field: writable C-contiguous arrays, Python scalars.

    Numba compiles one machine-code version per argument type, and read-only, strided or
    differently typed inputs are distinct types; uniform inputs keep it to one compilation.
    """
    return type(bundle)(*(_fix(v) for v in bundle))


def run_compiled(
    sim: Any,
    q: np.ndarray,
    v: np.ndarray,
    rng: np.random.Generator,
    progress: Callable[[], Any] | None = None,
    strict: bool = True,
) -> RunLog | None:
    """Run ``sim`` from (q, v) (B, n) on the compiled loop.

    Args:
        sim: The simulation.
        q: Initial joint positions (B, n) [rad].
        v: Initial joint velocities (B, n) [rad/s].
        rng: Generator handed to the disturbances' ``reset``.
        progress: Makes the tqdm bar (or None) once the run is known to be compiled.
        strict: Raise if ``sim`` has no compiled form; otherwise return None for it.

    Raises:
        ConfigError: If strict and a component has no compiled form (:func:`unsupported_reason`).
        DivergenceError: As the NumPy engine, with the simulated time.
    """
    forms = robot_forms(sim, strict)
    reason = unsupported_reason(sim, forms, strict)
    if reason is not None:
        if not strict:
            return None
        raise ConfigError(f"sim.engine: 'compiled' cannot run this simulation: {reason}")
    assert forms is not None
    bar = None if progress is None else progress()
    try:
        return _run(sim, forms, q, v, rng, bar)
    finally:
        if bar is not None:
            bar.close()


def estimate_arrays(sim: Any, forms: RobotForms, q: np.ndarray, v: np.ndarray):
    """EstimateArrays, the inverse flag, and n = Ŝ q̇ + ĝ and M̂ at the initial states.

    The flag is True when a varying M̂ is inverted every period, else None; the terms are the
    estimate's at the initial (measured) states.
    """
    est = sim.estimate
    true = sim.plant.terms(q, v)
    nominal = true if sim.nominal is None else sim.nominal.terms(q, v)
    terms0 = est.terms(q, v, nominal, compiled=False)  # (once: no batch step compiled)
    n = sim.plant.nv
    const = est.M_hat is not None
    M_hat = np.asarray(est.M_hat) if const else np.eye(n)
    own = forms.estimate is not None
    need_inverse = bool(sim.observers) or bool(getattr(sim.controller, "uses_inverse_inertia",
                                                      False))
    sc = est.scaling(n)  # (the estimate's one definition: model.estimate.scale_terms)
    arrays = EstimateArrays(sc.k, const, M_hat, np.linalg.inv(M_hat), own, sc.fric, sc.f_v,
                            sc.f_c, sc.f_o, sc.f_eps)
    M0 = np.array(np.broadcast_to(terms0.M, (q.shape[0], n, n)))
    return arrays, flag(need_inverse and not const), terms0.Cv + terms0.g, M0


def _home(sim: Any, q: np.ndarray) -> np.ndarray:
    """The null-space posture target of every run: q_home, or the run's start pose."""
    ns = getattr(sim.controller, "null_space", None)
    if ns is None or ns.q_home is None:
        return q.copy()
    return np.broadcast_to(ns.q_home, q.shape).copy()


def _run(sim: Any, forms: RobotForms, q: np.ndarray, v: np.ndarray,
         rng: np.random.Generator, progress: Any) -> RunLog:
    from phantom_ctrl.sim.core import kernel

    s = sim.settings
    K, (B, n) = s.n_periods, q.shape
    for d in sim.disturbances:
        d.reset(rng)
    sensors = sim.sensor_arrays()
    qm, vm = initial_sensor_state(sensors, q, v)[:2] if is_sensed(sensors) else (q, v)
    est, inv, n0, M0 = estimate_arrays(sim, forms, qm, vm)
    obs, names = lower_observers(sim, M0, est.const)
    nn = lower_network(sim)
    if nn.log:
        names += network_signals(nn.sep >= 0, nn.std, nn.acc)
    task_names: tuple[str, ...] = TASK_SIGNALS
    if is_sensed(sensors):  # the kernel writes them last
        names += SENSED_JOINT_SIGNALS
        task_names += SENSED_TASK_SIGNALS
    ref = ReferenceArrays(*(_compact(a) for a in task_reference(
        sim.plant, sim.trajectory, np.arange(K) * s.dt, B)))
    forces = lower_disturbances(sim.disturbances, K, B, n, s, sim.trajectory)
    state = uniform(initial_state(q, v, n0, M0, _home(sim, q), obs, len(sim.observers),
                                   sensors))
    rows = -(-K // s.log_every)
    jb = np.zeros((len(JOINT_SIGNALS) + len(names), rows, B, n))
    tb = np.zeros((len(task_names), rows, B, 3))
    status = np.zeros((B, 3), dtype=np.int64)
    # the payload-free robot only under a rigid payload, the estimate's robot only if it has its
    # own; else None (no arrays to pass, and no payload code in the loop)
    rn = forms.nominal if sim.nominal is not None else None
    control = _control(sim)
    law: Any = control.law
    est_parts = kernel.Estimation(plant_arrays(sim, forms), forms.plant, rn, forms.estimate, est,
                                  inv, obs, nn, sensors if is_sensed(sensors) else None)
    model = kernel.LoopModel(_fix(est_parts), _fix(control), _fix(forces), _fix(ref))
    output = kernel.LoopOutput(jb, tb, int(s.log_every), status)
    edges = np.linspace(0, B, min(s.threads or os.cpu_count() or 1, B) + 1).astype(int)
    blocks = list(zip(edges[:-1].tolist(), edges[1:].tolist(), strict=True))
    # one scratch per thread, reused over the chunks
    est_model = model.est
    work = [kernel.scratch(nn, n, est_model.rp, est_model.rn, est_model.re, is_sensed(sensors), law)
            for _ in blocks]
    # (a law, sensor model or observer class from outside the package: compiled in this
    # process only)
    builtin = cacheable(law) and cacheable(sensors) and is_builtin_layout(obs)
    run_periods = kernel.run_periods if builtin else uncached(kernel.run_periods)
    with compile_level():  # compiles the loop, or loads it from the cache: no period runs
        run_periods((0, 0), (0, B), model, state, output, work[0])
    with ThreadPoolExecutor(len(blocks)) if len(blocks) > 1 else nullcontext() as pool:
        for k0 in range(0, K, CHUNK_PERIODS):
            k1 = min(k0 + CHUNK_PERIODS, K)
            if pool is None:
                run_periods((k0, k1), (0, B), model, state, output, work[0])
            else:  # disjoint run ranges, the GIL released: the threads run in parallel
                list(pool.map(lambda r, w, k0=k0, k1=k1: run_periods((k0, k1), r, model, state,
                                                                     output, w), blocks, work))
            if status[:, 0].any():
                raise _divergence(sim, state, status)
            if progress is not None:
                progress.update((k1 - k0) * s.dt)
    t = np.arange(rows) * s.log_every * s.dt
    sig = dict(zip(JOINT_SIGNALS + names, jb, strict=True))
    sig.update(zip(task_names, tb, strict=True))
    order = JOINT_SIGNALS + TASK_SIGNALS + names + task_names[len(TASK_SIGNALS):]
    return RunLog(t, {name: sig[name] for name in order}, dict(sim.metadata, engine="compiled"))


def _divergence(sim: Any, state: Any, status: np.ndarray) -> DivergenceError:
    """The error of the earliest diverged run, worded as the NumPy engine's."""
    from phantom_ctrl.sim.core import kernel

    dt = sim.settings.dt
    bad = np.flatnonzero(status[:, 0])
    # a state diverges at the end of its period (t_k + dt); a torque at its start (t_k)
    when = [(2 * status[b, 1] + (status[b, 0] != kernel.TORQUE_NON_FINITE), b) for b in bad]
    first, b = min(when)
    code, k, i = status[b]
    if code == kernel.TORQUE_NON_FINITE:
        return DivergenceError.non_finite_torque(k * dt)
    t = k * dt + dt
    if any(status[c, 0] == kernel.NON_FINITE for w, c in when if w == first):
        return DivergenceError.non_finite_state(t)
    robot = sim.plant
    return DivergenceError.past_limits(t, int(b), int(i), state.q[b, i], robot.q_lower[i],
                                       robot.q_upper[i])
