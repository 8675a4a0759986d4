"""Realistic sensing and actuation: what a controller on a real robot sees and commands.

The ``sensors:`` config section. Without it the controller, the observers and the learned
model see the exact joint state and the plant receives exactly the commanded torque. With it,
every period (docs/design.md, "sensing"):

* **encoders** quantise each joint angle to its resolution Δ [rad per count],
  q_m = Δ · round(q / Δ);
* **velocity** is the backward difference of the quantised angles, (q_m,k − q_m,k−1) / dt,
  through a first-order low-pass filter of cutoff f_c [Hz] (discretised exactly,
  α = 1 − exp(−2π f_c dt)); at t = 0 it is the initial velocity;
* **actuation** applies the torque commanded ``delay`` periods earlier (zero before the
  first command reaches the motor) plus white Gaussian noise of standard deviation σ [N·m]
  per joint. The observers are given the commanded torque, as on a real robot, so delay and
  noise are part of the internal disturbance they estimate (the simulator's ground truth
  ``tau_int`` includes τ_applied − τ_cmd).

The noise is a counter-based generator (splitmix64 of seed, run, period, joint, then
Box–Muller): deterministic, identical on both engines and for any chunking or threading of a
batch, and without memory for the horizon. The steps are compiled and shared by the NumPy
engine's :class:`Sensors` and the compiled loop.

**The sensor contract** (docs/design.md §6). A sensor model is a config section registered in
:data:`~phantom_ctrl.components.SENSORS` (``sensors.type`` names it; a section without
``type`` is the built-in ``encoders``) whose factory ``(cfg, n, dt, seed)`` returns the
model's frozen parameters as a namedtuple, and for that namedtuple's class
:func:`register_sensing` records three things: the compiled ``measure(model, k, dt, q, v,
memory, out)`` (the angles and velocities the controller sees), the compiled ``actuate(model,
run, k, tau_cmd, buffer, out)`` (the torque the plant gets) and ``memory(model, q0, v0)``,
the initial (q_prev, v_filt, buffer) of B runs — arrays with a leading run axis that the two
steps own (their shapes are the model's). The NumPy engine and the compiled loop call
:func:`sense` and :func:`actuate`, which run the steps registered for the model's type
(looked up when the loop is compiled, so a model registered at any time runs compiled).
"""

from __future__ import annotations

import math
from collections import namedtuple
from collections.abc import Callable
from typing import Any, Literal, NamedTuple

import numpy as np
from numba.extending import overload
from pydantic import Field, field_validator

from phantom_ctrl.components import SENSORS, Gain, Strict
from phantom_ctrl.errors import ConfigError
from phantom_ctrl.jit import njit
from phantom_ctrl.linalg import INTERNAL

__all__ = ["SensorsCfg", "Sensors", "SensorArrays", "NoSensors", "measure_step",
           "filtered_difference", "low_pass_alpha", "actuate_step", "gaussian", "sensor_arrays",
           "initial_sensor_state", "register_sensing", "sense", "actuate", "is_sensed"]

# res: encoder resolution per joint [rad] (0: exact); alpha: the filter's coefficient (1: no
# filter); difference: velocity from the angles (else the exact velocity); sigma: torque noise
# per joint [N·m]; delay [periods]; seed
SensorArrays = namedtuple("SensorArrays", "on res alpha difference sigma delay seed")
#: Exact sensing (the same fields, ``on`` False); the compiled loop is then given no sensors
#: (None) and contains no sensor code.
_namedtuple: Any = namedtuple  # the same fields as its twin, not literals
NoSensors = _namedtuple("NoSensors", SensorArrays._fields)


class SensorsCfg(Strict):
    """The ``sensors:`` section: encoder, velocity estimate, actuation delay and torque noise.

    Attributes:
        type: ``encoders`` (the built-in model; the default).
        encoder_resolution: Joint angle quantum [rad per count], one value or one per joint;
            0 = exact angles.
        velocity: ``difference`` (from the quantised angles, then the filter) or ``exact``.
        velocity_cutoff: Cutoff of the first-order velocity filter [Hz]; null = unfiltered.
        torque_noise: Standard deviation of the applied torque's noise [N·m], one value or
            one per joint.
        delay: Periods between a torque command and its application (0 = same period).
        seed: Seed of the torque noise; null = the run's ``sim.seed``.
    """

    type: Literal["encoders"] = "encoders"
    encoder_resolution: Gain = 0.0
    velocity: Literal["difference", "exact"] = "difference"
    velocity_cutoff: float | None = Field(None, gt=0)
    torque_noise: Gain = 0.0
    delay: int = Field(0, ge=0, le=1000)
    seed: int | None = Field(None, ge=0)

    @field_validator("encoder_resolution", "torque_noise")
    @classmethod
    def _non_negative(cls, value: Gain) -> Gain:
        values = value if isinstance(value, list) else [value]
        if not values or any(not math.isfinite(x) or x < 0 for x in values):
            raise ValueError("must be finite and ≥ 0 (one value or one per joint)")
        return value


def _per_joint(value: Gain, n: int, key: str) -> np.ndarray:
    a = np.asarray(value, dtype=float)
    if a.ndim == 0:
        return np.full(n, float(a))
    if a.shape != (n,):
        raise ConfigError(f"sensors.{key}: expected one value or {n} (one per joint), "
                          f"got {a.shape[0]}")
    return a.copy()


def low_pass_alpha(cutoff: float | None, dt: float) -> float:
    """α = 1 − exp(−2π f_c dt) of the first-order filter of cutoff f_c [Hz] (None: 1, no filter)."""
    return 1.0 if cutoff is None else 1.0 - math.exp(-2.0 * math.pi * cutoff * dt)


def sensor_arrays(cfg: Any, n: int, dt: float, seed: int) -> Any:
    """The compiled form of the ``sensors:`` section ``cfg`` for n joints at period dt [s].

    NoSensors without a section (exact sensing); else the model its registered factory
    builds, which must be of a class with compiled steps (:func:`register_sensing`).

    Raises:
        ConfigError: The model's class has no registered steps.
    """
    if cfg is None:
        return NoSensors(False, np.zeros(n), 1.0, False, np.zeros(n), 0, 0)
    model = SENSORS.build(cfg, n, dt, seed)
    if type(model) not in _SENSING:
        raise ConfigError(f"sensors.type {cfg.type!r}: its model {type(model).__name__} has no "
                          "compiled steps (phantom_ctrl.sensors.register_sensing)")
    return model


@SENSORS.register(SensorsCfg)
def _encoders(cfg: SensorsCfg, n: int, dt: float, seed: int) -> SensorArrays:
    """The built-in model: encoders, the filtered velocity, actuation delay and noise."""
    cutoff = cfg.velocity_cutoff
    if cutoff is not None and cutoff >= 0.5 / dt:
        raise ConfigError(f"sensors.velocity_cutoff: {cutoff:g} Hz is not below the Nyquist "
                          f"frequency {0.5 / dt:g} Hz of the control period")
    alpha = low_pass_alpha(cutoff, dt)
    return SensorArrays(True, _per_joint(cfg.encoder_resolution, n, "encoder_resolution"),
                        alpha, cfg.velocity == "difference",
                        _per_joint(cfg.torque_noise, n, "torque_noise"), int(cfg.delay),
                        int(seed if cfg.seed is None else cfg.seed))


def is_sensed(arrays: Any) -> bool:
    """Whether a run has sensors (a model other than :data:`NoSensors`)."""
    return not isinstance(arrays, NoSensors)


class _Sensing(NamedTuple):
    measure: Any
    actuate: Any
    memory: Callable[[Any, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]


_SENSING: dict[type, _Sensing] = {}


def register_sensing(model: type, *, measure: Any, actuate: Any,
                     memory: Callable[[Any, np.ndarray, np.ndarray], tuple]) -> None:
    """Register a sensor model's steps for its parameters' class ``model``.

    Args:
        model: The namedtuple class of the model's parameters (its type selects the steps).
        measure: Compiled ``measure(model, k, dt, q, v, memory, out)``: one run's measured
            (q, v) [rad, rad/s] at period k into ``out`` = (qm, vm), from the true (q, v);
            ``memory`` = (q_prev, v_filt), the run's rows of the model's memory.
        actuate: Compiled ``actuate(model, run, k, tau_cmd, buffer, out)``: the torque [N·m]
            the plant gets at period k for the command ``tau_cmd``, into ``out``; ``buffer``
            is the run's row of the third memory array.
        memory: ``memory(model, q0, v0)``: (q_prev, v_filt, buffer) of B runs at t = 0 (each
            with a leading run axis; the steps' own state).
    """
    known = _SENSING.get(model)
    entry = _Sensing(measure, actuate, memory)
    if known is not None and known != entry:
        raise ValueError(f"sensor steps are registered twice for {model.__name__}")
    _SENSING[model] = entry


def sense(se, k, dt, q, v, memory, out):  # pragma: no cover - compiled when a caller is
    """The measured (q, v) of one run at period k into ``out``: the model's registered step.

    In compiled code the step is chosen by the model's type when the caller is compiled;
    with the JIT disabled, by its class here.
    """
    _SENSING[type(se)].measure(se, k, dt, q, v, memory, out)


@overload(sense, jit_options=dict(INTERNAL, _nrt=False))
def _sense_impl(se, k, dt, q, v, memory, out):
    entry = _SENSING.get(getattr(se, "instance_class", None))
    if entry is None:
        return None
    step = entry.measure

    def impl(se, k, dt, q, v, memory, out):  # pragma: no cover - compiled
        step(se, k, dt, q, v, memory, out)
    return impl


def actuate(se, run, k, tau_cmd, buffer, out):  # pragma: no cover - compiled when a caller is
    """The torque [N·m] the plant gets at period k into ``out``: the model's registered step."""
    _SENSING[type(se)].actuate(se, run, k, tau_cmd, buffer, out)


@overload(actuate, jit_options=dict(INTERNAL, _nrt=False))
def _actuate_impl(se, run, k, tau_cmd, buffer, out):
    entry = _SENSING.get(getattr(se, "instance_class", None))
    if entry is None:
        return None
    step = entry.actuate

    def impl(se, run, k, tau_cmd, buffer, out):  # pragma: no cover - compiled
        step(se, run, k, tau_cmd, buffer, out)
    return impl


@njit(cache=True)
def measure_step(se, k, dt, q, v, memory, out):  # pragma: no cover - compiled
    """Measured angles and velocities ``out`` = (qm, vm) [rad, rad/s] of one run at period k.

    ``se``: the sensors' arrays (:func:`sensor_arrays`: the encoders' resolution, the
    velocity filter's α, whether the velocity is the filtered difference of the angles);
    ``memory`` = (q_prev, v_filt), the last measured angles and the filter's state, updated in
    place (initialise them with the quantised q0 and with v0).
    """
    res, alpha, difference = se.res, se.alpha, se.difference
    (q_prev, v_filt), (qm, vm) = memory, out
    n = q.shape[0]
    for i in range(n):
        r = res[i]
        qm[i] = q[i] if r <= 0.0 else r * math.floor(q[i] / r + 0.5)
    if not difference:
        for i in range(n):
            vm[i] = v[i]
        return
    filtered_difference(alpha, k, dt, qm, q_prev, v_filt, vm)


@njit(cache=True)
def filtered_difference(alpha, k, dt, x, x_prev, x_filt, out):  # pragma: no cover - compiled
    """The backward difference (x_k − x_{k−1}) / dt through the first-order filter α.

    ``x_prev`` (the last sample) and ``x_filt`` (the filter's state) are updated in place;
    at k = 0 there is no difference yet and ``out`` is the filter's initial state. The
    sensors' velocity from the angles, and the learned model's acceleration check
    (:mod:`phantom_ctrl.learning.domain`) from the velocity.
    """
    for i in range(x.shape[0]):
        if k > 0:
            raw = (x[i] - x_prev[i]) / dt
            x_filt[i] = x_filt[i] + alpha * (raw - x_filt[i])
        out[i] = x_filt[i]
        x_prev[i] = x[i]


@njit(cache=True, inline="always")
def _mix(z):  # pragma: no cover - compiled
    """The splitmix64 finaliser (a bijective 64-bit hash)."""
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@njit(cache=True)
def gaussian(seed, run, k, i):  # pragma: no cover - compiled
    """A standard normal sample, a pure function of (seed, run, period k, joint i)."""
    golden = np.uint64(0x9E3779B97F4A7C15)
    z = _mix(np.uint64(seed) * golden + np.uint64(run))
    z = _mix(z + np.uint64(k) * golden)
    z1 = _mix(z + np.uint64(2 * i + 1))
    z2 = _mix(z + np.uint64(2 * i + 2))
    u1 = (float(z1 >> np.uint64(11)) + 1.0) * 2.0 ** -53  # (0, 1]
    u2 = float(z2 >> np.uint64(11)) * 2.0 ** -53
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


@njit(cache=True)
def actuate_step(sigma, delay, seed, run, k, tau_cmd, buffer, out):  # pragma: no cover
    """The torque the plant receives at period k [N·m]: delayed command plus noise.

    ``buffer`` (delay + 1, n) holds the last commands (the actuator's state, zero at start).
    """
    slots = buffer.shape[0]
    n = tau_cmd.shape[0]
    slot = k % slots
    for i in range(n):
        buffer[slot, i] = tau_cmd[i]
    src = (k - delay) % slots
    for i in range(n):
        applied = buffer[src, i] if k >= delay else 0.0
        if sigma[i] > 0.0:
            applied += sigma[i] * gaussian(seed, run, k, i)
        out[i] = applied


def initial_sensor_state(arrays: Any, q0: np.ndarray, v0: np.ndarray):
    """(q_prev, v_filt, buffer) of B runs at t = 0: the registered memory of the model."""
    return _SENSING[type(arrays)].memory(arrays, q0, v0)


def _encoder_memory(arrays: Any, q0: np.ndarray, v0: np.ndarray):
    """The built-in model's memory at t = 0: quantised q0, v0, no command yet."""
    res = arrays.res
    qm = np.where(res > 0, res * np.floor(q0 / np.where(res > 0, res, 1.0) + 0.5), q0)
    buffer = np.zeros((q0.shape[0], arrays.delay + 1, q0.shape[1]))
    return qm.astype(float), np.array(v0, dtype=float), buffer


@njit(cache=True)
def _encoder_actuate(se, run, k, tau_cmd, buffer, out):  # pragma: no cover - compiled
    actuate_step(se.sigma, se.delay, se.seed, run, k, tau_cmd, buffer, out)


for _model in (SensorArrays, NoSensors):  # (exact sensing: the NumPy engine has no Sensors)
    register_sensing(_model, measure=measure_step, actuate=_encoder_actuate,
                     memory=_encoder_memory)


class Sensors:
    """The sensing and actuation of B runs for the NumPy engine (the compiled steps above).

    Args:
        arrays: The model (:func:`sensor_arrays`); its registered steps run.
        dt: Control period [s].
    """

    def __init__(self, arrays: Any, dt: float):
        self.arrays = arrays
        self.dt = float(dt)
        self._state: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def reset(self, q0: np.ndarray, v0: np.ndarray) -> None:
        """Start B runs at (q0, v0) (B, n)."""
        self._state = initial_sensor_state(self.arrays, q0, v0)

    def measure(self, k: int, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Measured (q, v) (B, n) at period k [rad, rad/s]."""
        if self._state is None:
            raise RuntimeError("Sensors.measure before reset")
        a, (q_prev, v_filt, _) = self.arrays, self._state
        qm, vm = np.empty_like(q), np.empty_like(v)
        for b in range(q.shape[0]):
            sense(a, k, self.dt, q[b], v[b], (q_prev[b], v_filt[b]), (qm[b], vm[b]))
        return qm, vm

    def actuate(self, k: int, tau_cmd: np.ndarray) -> np.ndarray:
        """The torque (B, n) [N·m] the plant receives at period k."""
        if self._state is None:
            raise RuntimeError("Sensors.actuate before reset")
        a, buffer = self.arrays, self._state[2]
        out = np.empty_like(tau_cmd)
        for b in range(tau_cmd.shape[0]):
            actuate(a, b, k, np.ascontiguousarray(tau_cmd[b]), buffer[b], out[b])
        return out
