"""The sensors' contract: a sensor model written outside the package runs on both engines."""

import dataclasses
from collections import namedtuple
from typing import Literal

import numpy as np
import pytest

from phantom_ctrl.components import SENSORS, Strict
from phantom_ctrl.errors import ConfigError
from phantom_ctrl.jit import njit
from phantom_ctrl.sensors import register_sensing
from phantom_ctrl.sim.build import build
from phantom_ctrl.sim.config import parse_config

CFG = {"sim": {"duration": 0.2}, "observers": ["ndob"], "disturbances": [
    {"type": "payload", "mass": 0.05, "start_time": 0.05}]}


class OffsetCfg(Strict):
    """Encoders with a constant offset [rad], an actuator with a torque gain."""

    type: Literal["offset_encoders"] = "offset_encoders"
    offset: float = 0.0
    gain: float = 1.0


Offset = namedtuple("Offset", "offset gain")
Unregistered = namedtuple("Unregistered", "offset gain")


class UnregisteredCfg(OffsetCfg):
    type: Literal["unregistered_encoders"] = "unregistered_encoders"  # type: ignore[assignment]


@SENSORS.register(OffsetCfg)
def _offset(cfg, n, dt, seed):
    return Offset(np.full(n, cfg.offset), float(cfg.gain))


@SENSORS.register(UnregisteredCfg)
def _unregistered(cfg, n, dt, seed):
    return Unregistered(np.full(n, cfg.offset), float(cfg.gain))


@njit(cache=False)
def offset_measure(se, k, dt, q, v, memory, out):
    qm, vm = out
    for i in range(q.shape[0]):
        qm[i] = q[i] + se.offset[i]
        vm[i] = v[i]


@njit(cache=False)
def offset_actuate(se, run, k, tau_cmd, buffer, out):
    for i in range(tau_cmd.shape[0]):
        out[i] = se.gain * tau_cmd[i]


def offset_memory(se, q0, v0):
    return q0 + se.offset, v0.copy(), np.zeros((q0.shape[0], 1, q0.shape[1]))


register_sensing(Offset, measure=offset_measure, actuate=offset_actuate, memory=offset_memory)


def _run(sensors, engine, **sections):
    b = build(parse_config(dict(CFG, **sections)))
    sim = dataclasses.replace(b.simulation, sensors=sensors,
                              settings=b.simulation.settings.model_copy(update={"engine": engine}))
    return sim.run(b.q0, b.v0)


def test_a_users_sensor_model_runs_compiled_as_on_numpy():
    sensors = OffsetCfg(offset=2e-3, gain=0.9)
    ours, numpy = _run(sensors, "auto"), _run(sensors, "numpy")
    assert ours.metadata["engine"] == "compiled" and numpy.metadata["engine"] == "numpy"
    assert set(ours.signals) == set(numpy.signals)
    for name in numpy.signals:
        scale = max(np.abs(numpy[name]).max(), 1e-12)
        np.testing.assert_allclose(ours[name], numpy[name], rtol=0, atol=1e-9 * scale,
                                   err_msg=name)
    # what the controller saw is the model's: the offset angles, the true velocities
    np.testing.assert_allclose(ours["q_meas"] - ours["q"], 2e-3, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(ours["v_meas"], ours["v"])


def test_the_plant_gets_the_models_torque():
    """With an actuator gain of 0 the plant moves without the controller, whatever its gains."""
    dead = OffsetCfg(gain=0.0)
    soft = _run(dead, "auto", controller={"stiffness": 50.0})
    stiff = _run(dead, "auto", controller={"stiffness": 400.0})
    assert not np.allclose(soft["tau_cmd"], stiff["tau_cmd"])
    np.testing.assert_array_equal(soft["q"], stiff["q"])


def test_the_exact_model_changes_nothing_but_the_columns():
    exact, none = _run(OffsetCfg(), "auto"), _run(None, "auto")
    for name in none.signals:
        np.testing.assert_allclose(exact[name], none[name], rtol=0, atol=1e-12, err_msg=name)


def test_a_model_without_compiled_steps_is_named():
    with pytest.raises(ConfigError, match="unregistered_encoders.*Unregistered has no compiled"):
        _run(UnregisteredCfg(), "auto")
