"""Lowering a :class:`~phantom_ctrl.sim.engine.Simulation` to the compiled loop, and running it.

``sim.engine: auto`` (the default) runs a simulation on the compiled loop of
:mod:`phantom_ctrl.sim.kernel` when every component has a compiled form, and on the NumPy
engine otherwise; ``compiled`` insists (a ConfigError names the component that has none);
``numpy`` never compiles. The compiled loop covers the paper's closed loop on the Phantom:

* plant and estimate: the closed-form Phantom (``robot.backend: analytic``), also carrying a
  rigid payload; the paper's scaled estimate (Ŝ = (1 − e)S, ĝ = (1 − e)g) of the plant or of
  its own (perturbed, identified) Phantom, with a constant M̂; Stribeck friction;
  semi-implicit Euler with any number of substeps; optional saturation;
* controller: impedance (Eq. 3, no null-space term) or PD with gravity compensation (Eq. 4);
* observers: any of NDOB (Eq. 7, explicit or implicit), GMO, ESO (velocity or position) and
  DKF side by side;
* compensation: none, one observer's estimate, or the learned fNN / cNN of
  :mod:`phantom_ctrl.learning` (``BayesianMLPRegressor``, ``CascadeForwardRegressor``) on
  [x, ẋ] or on the features of a ``FeatureRegressor`` (x, ẋ, tanh(ẋ / v0)), which can also be
  logged as ``tau_nn`` / ``tau_ext_hat``;
* disturbances: payload weight, Fourier force (Eq. 8), human force profile, constant joint
  torque (all sampled over the horizon at the substep times beforehand), half-space and box
  virtual fixtures (evaluated in the loop on the true state).

Anything else — other robots (Pinocchio), other regressors (scikit-learn pipelines, NARX),
RK4, a state-dependent M̂ (``estimate.mass_matrix: null``) — runs on
NumPy. Both engines evaluate the same expressions in the same order; they differ by
round-off only (libm vs NumPy transcendental functions, the 3 × 3 solve), see
``tests/sim/test_compiled.py``.
"""

from __future__ import annotations

import os
from collections import namedtuple
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from contextlib import nullcontext
from typing import Any

import numpy as np

from phantom_ctrl.errors import ConfigError, DivergenceError
from phantom_ctrl.sim.log import RunLog
from phantom_ctrl.sim.lowering import (
    ClosedForms,
    RunState,
    closed_forms,
    initial_state,
    lower_disturbances,
    lower_network,
    lower_observers,
    unsupported_reason,
)
from phantom_ctrl.sim.recorder import Recorder
from phantom_ctrl.sim.reference import task_reference

__all__ = ["run_compiled", "unsupported_reason", "CHUNK_PERIODS"]

CHUNK_PERIODS = 1000  # periods per kernel call: the progress bar moves once per simulated s

# p: the plant's closed-form parameters; p_nom: the payload-free robot's (rigid payload)
PlantArrays = namedtuple("PlantArrays", "p p_nom rigid dt substeps has_friction Fc dF Fv vs "
                                        "sigma smooth lower upper")
# k = 1 − e; p: the estimate's own robot (perturbed, identified) if ``own``
EstimateArrays = namedtuple("EstimateArrays", "k M_hat p own")
ControlArrays = namedtuple("ControlArrays", "kind K D lam saturate limit")
ReferenceArrays = namedtuple("ReferenceArrays", "x xd xdd")


def _plant(sim: Any, forms: ClosedForms) -> PlantArrays:
    s, f, robot = sim.settings, sim.friction, sim.plant
    zeros = np.zeros(3)
    has = f is not None
    return PlantArrays(
        forms.plant.parameter_vector, forms.nominal.parameter_vector, sim.nominal is not None,
        float(s.dt), int(s.substeps), has,
        f.Fc if has else zeros, f.Fs - f.Fc if has else zeros, f.Fv if has else zeros,
        f.vs if has else np.ones(3), float(f.sigma) if has else 2.0,
        float(f.smooth_velocity or 0.0) if has else 0.0,
        robot.q_lower - s.divergence_margin, robot.q_upper + s.divergence_margin,
    )


def _control(sim: Any) -> ControlArrays:
    from phantom_ctrl.controllers.pd_gravity import PDGravityController

    c = sim.controller
    pd = isinstance(c, PDGravityController)
    lam = 0.0 if pd or c.singular_damping is None else c.singular_damping
    limit = np.asarray(sim.plant.effort_limit, dtype=float)
    return ControlArrays(int(pd), c.K, c.D, float(lam), bool(sim.settings.saturate), limit)


def _compact(a: np.ndarray) -> np.ndarray:
    """A (K, B, 3) reference as a contiguous array, keeping a broadcast run axis at length 1."""
    if a.shape[1] > 1 and a.strides[1] == 0:
        a = a[:, :1]
    return np.ascontiguousarray(a, dtype=float)


def _uniform(bundle: Any) -> Any:
    """The bundle with one type per field: writable C-contiguous arrays, Python scalars.

    Numba compiles one machine-code version per argument type, and read-only, strided or
    differently typed inputs are distinct types; uniform inputs keep it to one compilation.
    """
    def fix(value: Any) -> Any:
        if isinstance(value, np.ndarray):
            dtype = value.dtype if value.dtype in (np.bool_, np.int64) else np.float64
            return np.array(value, dtype=dtype, order="C", copy=True)
        if isinstance(value, (bool, np.bool_)):
            return bool(value)
        if isinstance(value, (int, np.integer)):
            return int(value)
        return float(value)

    return type(bundle)(*(fix(v) for v in bundle))


def run_compiled(
    sim: Any,
    q: np.ndarray,
    v: np.ndarray,
    rng: np.random.Generator,
    progress: Callable[[], Any] | None = None,
    strict: bool = True,
) -> RunLog | None:
    """Run ``sim`` from (q, v) (B, 3) on the compiled loop.

    Args:
        sim: The simulation.
        q: Initial joint positions (B, 3) [rad].
        v: Initial joint velocities (B, 3) [rad/s].
        rng: Generator handed to the disturbances' ``reset``.
        progress: Makes the tqdm bar (or None) once the run is known to be compiled.
        strict: Raise if ``sim`` has no compiled form; otherwise return None for it.

    Raises:
        ConfigError: If strict and a component has no compiled form (:func:`unsupported_reason`).
        DivergenceError: As the NumPy engine, with the simulated time.
    """
    forms = closed_forms(sim)
    reason = unsupported_reason(sim, forms)
    if reason is not None:
        if not strict:
            return None
        raise ConfigError(f"sim.engine: 'compiled' cannot run this simulation: {reason}")
    bar = None if progress is None else progress()
    try:
        return _run(sim, forms, q, v, rng, bar)
    finally:
        if bar is not None:
            bar.close()


def _run(sim: Any, forms: ClosedForms, q: np.ndarray, v: np.ndarray,
         rng: np.random.Generator, progress: Any) -> RunLog:
    from phantom_ctrl.sim import kernel

    s = sim.settings
    K, B = s.n_periods, q.shape[0]
    for d in sim.disturbances:
        d.reset(rng)
    own = forms.estimate is not None
    p_est = forms.estimate.parameter_vector if own else np.zeros(10)
    est = EstimateArrays(1.0 - sim.estimate.model_error, np.asarray(sim.estimate.M_hat), p_est,
                         own)
    obs, names = lower_observers(sim, est.M_hat)
    nn = lower_network(sim)
    if nn.log:
        names += ("tau_nn",) + (("tau_ext_hat",) if nn.sep >= 0 else ())
    ref = ReferenceArrays(*(_compact(a) for a in task_reference(
        sim.plant, sim.trajectory, np.arange(K) * s.dt, B)))
    forces = lower_disturbances(sim.disturbances, K, B, s)
    state = _uniform(initial_state(forms, q, v, est.k, obs, len(sim.observers)))  # in place
    rows = -(-K // s.log_every)
    buf = np.zeros((len(kernel.SIGNALS) + len(names), rows, B, 3))
    status = np.zeros((B, 3), dtype=np.int64)
    parts = (_plant(sim, forms), est, _control(sim), obs, forces, nn, ref)
    args = (*(_uniform(p) for p in parts), state, buf, int(s.log_every), status)
    edges = np.linspace(0, B, min(s.threads or os.cpu_count() or 1, B) + 1).astype(int)
    blocks = list(zip(edges[:-1].tolist(), edges[1:].tolist(), strict=True))
    with ThreadPoolExecutor(len(blocks)) if len(blocks) > 1 else nullcontext() as pool:
        for k0 in range(0, K, CHUNK_PERIODS):
            k1 = min(k0 + CHUNK_PERIODS, K)
            if pool is None:
                kernel.run_periods(k0, k1, 0, B, *args)
            else:  # disjoint run ranges, the GIL released: the threads run in parallel
                list(pool.map(lambda r, k0=k0, k1=k1: kernel.run_periods(k0, k1, *r, *args),
                              blocks))
            if status[:, 0].any():
                raise _divergence(sim, state, status)
            if progress is not None:
                progress.update((k1 - k0) * s.dt)
    t = np.arange(rows) * s.log_every * s.dt
    sig = dict(zip(kernel.SIGNALS + names, buf, strict=True))
    order = Recorder.JOINT + Recorder.TASK + names
    return RunLog(t, {name: sig[name] for name in order}, dict(sim.metadata, engine="compiled"))


def _divergence(sim: Any, state: RunState, status: np.ndarray) -> DivergenceError:
    """The error of the earliest diverged run, worded as the NumPy engine's."""
    from phantom_ctrl.sim import kernel

    dt = sim.settings.dt
    bad = np.flatnonzero(status[:, 0])
    # a state diverges at the end of its period (t_k + dt); a torque at its start (t_k)
    when = [(2 * status[b, 1] + (status[b, 0] != kernel.TORQUE_NON_FINITE), b) for b in bad]
    first, b = min(when)
    code, k, i = status[b]
    if code == kernel.TORQUE_NON_FINITE:
        return DivergenceError(
            "impedance controller diverged: non-finite torque (singular task Jacobian? "
            "set controller.singular_damping > 0)", k * dt)
    t = k * dt + dt
    if any(status[c, 0] == kernel.NON_FINITE for w, c in when if w == first):
        return DivergenceError("simulation diverged: non-finite state", t)
    robot = sim.plant
    return DivergenceError(
        f"simulation diverged: run {b} joint {i + 1} at {state.q[b, i]:.3f} rad is far past "
        f"its limits [{robot.q_lower[i]:.3f}, {robot.q_upper[i]:.3f}] rad", t)
