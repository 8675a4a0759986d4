"""The batched 1 kHz closed loop (docs/design.md §3).

One control period, for B runs in lock step:
1. dynamics terms of the true plant and of the estimate model at the measured state;
2. the reference of this instant (precomputed for the horizon, task space);
3. observers updated with the torque commanded over the last period (ZOH, causal);
4. controller → minus compensation → optional saturation;
5. disturbances on the true state; 6. the plant integrated in substeps under the applied
   torque (the command, delayed and noisy with a ``sensors:`` section);
7. a log row every ``log_every`` periods, with the ground truth τ_ext, τ_int, τ_dist.

With sensors (:mod:`phantom_ctrl.sensors`) the measured state is quantised and its velocity
differenced and filtered; without, it is the true state.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from phantom_ctrl.controllers.base import Controller, TaskReference
from phantom_ctrl.controllers.compensation import (
    Compensator,
    NoCompensation,
    predict_internal,
)
from phantom_ctrl.disturbances.base import Disturbance
from phantom_ctrl.errors import ConfigError, DivergenceError
from phantom_ctrl.io.log import (
    SENSED_JOINT_SIGNALS,
    SENSED_TASK_SIGNALS,
    RunLog,
    network_signals,
)
from phantom_ctrl.learning.domain import DomainCheck, acceleration_bound_of
from phantom_ctrl.learning.separation import separate, std_model
from phantom_ctrl.model.estimate import EstimateModel
from phantom_ctrl.model.robot import RobotModel
from phantom_ctrl.model.terms import DynamicsTerms, State, as_batch
from phantom_ctrl.observers.base import Observer
from phantom_ctrl.sensors import Sensors, is_sensed, sensor_arrays
from phantom_ctrl.sim.core.plant_step import ModelTerms, internal_truth_batch
from phantom_ctrl.sim.plant import Plant, PlantStep
from phantom_ctrl.sim.recorder import Recorder
from phantom_ctrl.sim.reference import task_reference
from phantom_ctrl.sim.settings import SimSettings
from phantom_ctrl.trajectories.base import Trajectory

__all__ = ["SimSettings", "Simulation"]


class LogRow(NamedTuple):
    """What one log row of the NumPy engine is made of, at the period's start t = state.t.

    ``state`` the true state, ``true`` and ``est`` the plant's and the estimate's terms (the
    latter at the measured state with sensors), ``ref`` the task reference, ``tau`` the
    commanded and ``applied`` the applied torque [N·m], ``step`` the plant's step with its
    ground truth, ``hats`` the observers' estimates, ``measured`` the measured state (None
    without sensors).
    """

    state: State
    true: DynamicsTerms
    est: DynamicsTerms
    ref: TaskReference
    tau: np.ndarray
    applied: np.ndarray
    step: PlantStep
    hats: Mapping[str, np.ndarray]
    measured: State | None



@dataclass
class Simulation:
    """A plant, an estimate model, a controller and what acts on them, composed.

    Attributes:
        plant: The true robot.
        estimate: The controller's and observers' model.
        controller: Feedback law on the estimate model.
        trajectory: Reference motion (task or joint space).
        observers: Observers run side by side, by name (logged as ``tau_hat_<name>``).
        compensation: What is subtracted from the control torque.
        disturbances: Sources acting on the true plant.
        friction: Joint friction of the true plant (``torque(v)``), or None.
        residual_model: A learned τ_int model logged as ``tau_nn`` (and used for
            ``tau_ext_hat = tau_hat_<separation_observer> − tau_nn``), or None.
        separation_observer: Observer whose estimate is separated; default the first one.
        nominal: The payload-free robot when ``plant`` carries a rigid payload: the estimate is
            built from it and the payload's effect counts as external. None = ``plant``.
        settings: Timing and integration settings.
        sensors: Encoders, velocity estimate, actuation delay and noise; None = exact.
        metadata: Extra metadata stored in the log (config, version).
        preflight: What the checks before the first period saw
            (:class:`~phantom_ctrl.sim.checks.PreflightReport`); a divergence reports the
            check closest to failing. None: no checks ran.
    """

    plant: RobotModel
    estimate: EstimateModel
    controller: Controller
    trajectory: Trajectory
    observers: Mapping[str, Observer] = field(default_factory=dict)
    compensation: Compensator = field(default_factory=NoCompensation)
    disturbances: Sequence[Disturbance] = ()
    friction: Any = None
    residual_model: Any = None
    separation_observer: str | None = None
    nominal: RobotModel | None = None
    settings: SimSettings = field(default_factory=SimSettings)
    sensors: Any = None  # a registered sensors section (phantom_ctrl.sensors), or None
    metadata: dict[str, Any] = field(default_factory=dict)
    preflight: Any = None

    def sensor_arrays(self) -> Any:
        """The sensors' compiled form (:func:`~phantom_ctrl.sensors.sensor_arrays`)."""
        s = self.settings
        return sensor_arrays(self.sensors, self.plant.nv, s.dt, s.seed)

    def run(
        self,
        q0: np.ndarray,
        v0: np.ndarray | None = None,
        rng: np.random.Generator | None = None,
        progress: bool = False,
    ) -> RunLog:
        """Simulate B runs from the initial states (B, n) and return their log.

        Args:
            q0: Initial joint positions (B, n) or (n,) [rad].
            v0: Initial joint velocities [rad/s]; default zero.
            rng: Generator handed to the disturbances' ``reset``; default seed 0.
            progress: Show a progress bar (simulated seconds).

        Raises:
            DivergenceError: On a NaN state or a joint far past its limit, with the time.
        """
        q, v = self._initial_state(q0, v0)
        rng = np.random.default_rng(0) if rng is None else rng
        try:
            return self._run(q, v, rng, progress)
        except DivergenceError as exc:
            if self.preflight is None or exc.note is not None:
                raise
            raise exc.noted(self.preflight.divergence_note()) from None

    def _run(
        self, q: np.ndarray, v: np.ndarray, rng: np.random.Generator, progress: bool
    ) -> RunLog:
        s = self.settings
        if s.engine != "numpy":
            from phantom_ctrl.sim.core.compiled import run_compiled

            log = run_compiled(self, q, v, rng, lambda: _progress(progress, s.n_periods * s.dt),
                               strict=s.engine == "compiled")
            if log is not None:
                return log
        return self._run_numpy(q, v, rng, progress)

    def _run_numpy(
        self, q: np.ndarray, v: np.ndarray, rng: np.random.Generator, progress: bool
    ) -> RunLog:
        s = self.settings
        K, (B, n) = s.n_periods, q.shape
        ref = task_reference(self.plant, self.trajectory, np.arange(K) * s.dt, B)
        plant = Plant(self.plant, self.friction, self.disturbances, self.nominal, s)
        arrays = self.sensor_arrays()
        sensors = Sensors(arrays, s.dt) if is_sensed(arrays) else None
        state, true, nominal, est = self._reset(plant, q, v, rng, sensors)
        names = self._estimate_names()
        if sensors is not None:
            names += SENSED_JOINT_SIGNALS
        rec = Recorder(-(-K // s.log_every), B, n, names,
                       SENSED_TASK_SIGNALS if sensors is not None else ())
        hats = {name: np.zeros((B, n)) for name in self.observers}
        tau = np.zeros((B, n))
        domain = (DomainCheck(self.residual_model, B, n, s.log_every * s.dt)
                  if std_model(self.residual_model) is not None else None)
        bar = _progress(progress, K * s.dt)
        for k in range(K):
            if bar is not None and k % 1000 == 0 and k:
                bar.update(1000 * s.dt)
            t = k * s.dt
            if k > 0:
                true = plant.terms(q, v)
                nominal = plant.nominal_terms(q, v, true)
                state, est = self._estimate_at(plant, sensors, k, q, v, true, nominal)
            if k > 0:
                hats = {nm: o.update(state, tau, est, s.dt) for nm, o in self.observers.items()}
            r = TaskReference(ref[0][k], ref[1][k], ref[2][k])
            tau = (self.controller.compute(state, r, est)
                   - self.compensation.torque(state, est, hats))
            if s.saturate:
                lim = self.plant.effort_limit
                tau = np.clip(tau, -lim, lim)
            applied = tau if sensors is None else sensors.actuate(k, tau)
            log_row = k % s.log_every == 0
            q_k, v_k = q, v
            q, v, step = plant.advance(t, q, v, true, applied, want_truth=log_row,
                                       nominal=nominal)
            if step is not None:  # a log row
                self._record(rec, LogRow(State(t, q_k, v_k), true, est, r, tau, applied, step,
                                         hats, state if sensors is not None else None), domain)
            plant.check(q, v, t + s.dt)
        if bar is not None:
            bar.close()
        return rec.finish(dict(self.metadata, engine="numpy"))

    def _initial_state(
        self, q0: np.ndarray, v0: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray]:
        n = self.plant.nv
        q = as_batch(q0, n, "q0").copy()
        v = np.zeros_like(q) if v0 is None else as_batch(v0, n, "v0").copy()
        if v.shape != q.shape:
            raise ConfigError(f"v0 shape {v.shape} does not match q0 shape {q.shape}")
        return q, v

    def _reset(
        self, plant: Plant, q: np.ndarray, v: np.ndarray, rng: np.random.Generator,
        sensors: Sensors | None,
    ) -> tuple[State, DynamicsTerms, DynamicsTerms, DynamicsTerms]:
        """Reset every component at t = 0; the measured state, true, nominal, estimate terms.

        The controller and the observers start from the measured state.
        """
        for d in self.disturbances:
            d.reset(rng)
        if sensors is not None:
            sensors.reset(q, v)
        true = plant.terms(q, v)
        nominal = plant.nominal_terms(q, v, true)
        state, est = self._estimate_at(plant, sensors, 0, q, v, true, nominal)
        self.controller.reset(state)
        for obs in self.observers.values():
            obs.reset(state, est)
        return state, true, nominal, est

    def _estimate_at(
        self, plant: Plant, sensors: Sensors | None, k: int, q: np.ndarray, v: np.ndarray,
        true: DynamicsTerms, nominal: DynamicsTerms,
    ) -> tuple[State, DynamicsTerms]:
        """The measured state of period k and the estimate's terms there.

        Without sensors the measured state is the true state.
        """
        t = k * self.settings.dt
        if sensors is None:
            return State(t, q, v), self.estimate.terms(q, v, nominal)
        qm, vm = sensors.measure(k, q, v)
        measured = plant.terms(qm, vm)
        return State(t, qm, vm), self.estimate.terms(qm, vm, plant.nominal_terms(qm, vm, measured))

    def _estimate_names(self) -> tuple[str, ...]:
        names = tuple(f"tau_hat_{nm}" for nm in self.observers)
        if self.residual_model is not None:
            std = std_model(self.residual_model) is not None
            names += network_signals(bool(self.observers), std,
                                     std and acceleration_bound_of(self.residual_model) is not None)
        return names

    def _record(self, rec: Recorder, row: LogRow, domain: DomainCheck | None = None) -> None:
        """One log row: the true state, and with sensors what the controller saw (``row.est``).

        ``domain`` checks the row against the learned model's domain (its std, and the
        acceleration of the measured velocity over the log rows).
        """
        state, true, est, ref, tau, applied, step, hats, measured = row
        t = state.t
        nom = true if step.nominal is None else step.nominal
        tau_int = internal_truth_batch(step.tau_internal, applied, tau, step.tau_fric, step.qdd,
                                       ModelTerms(nom.M, nom.Cv, nom.g),
                                       ModelTerms(est.M, est.Cv, est.g))
        extra = {f"tau_hat_{nm}": h for nm, h in hats.items()}
        if measured is not None:
            extra.update(q_meas=measured.q, v_meas=measured.v, x_meas=est.x,
                         xdot_meas=est.xdot)
        if self.residual_model is not None:
            seen = state if measured is None else measured  # the state ``est`` is taken at
            if domain is None:
                nn = predict_internal(self.residual_model, seen, est)
            else:
                nn, std = predict_internal(self.residual_model, seen, est, return_std=True)
                extra["tau_nn_std"] = std
                extra.update(domain.step(seen.v, std))
            extra["tau_nn"] = nn
            if self.observers:
                sep = self.separation_observer or next(iter(self.observers))
                extra["tau_ext_hat"] = separate(hats[sep], nn)
        rec.record(
            t, q=state.q, v=state.v, x=true.x, xdot=true.xdot, x_des=ref.x, tau_cmd=tau,
            tau_ext=step.tau_external, tau_int=tau_int, tau_dist=step.tau_external + tau_int,
            F_ext=step.F_ext, F_contact=step.F_contact, **extra,
        )


def _progress(enabled: bool, total_s: float) -> Any:
    if not enabled:
        return None
    from tqdm.auto import tqdm

    # disable=None: no bar when stderr is not a terminal (logs, pipes, the CLI under test)
    return tqdm(total=round(total_s, 3), unit="sim s", desc="simulating", leave=False, disable=None)
