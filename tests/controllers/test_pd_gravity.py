"""PD with gravity compensation, Eq. (4): it holds a set point against gravity."""

from __future__ import annotations

import numpy as np
import pytest

from phantom_ctrl.controllers.pd_gravity import PDGravityController
from phantom_ctrl.errors import GainError
from phantom_ctrl.sim.run import simulate

BASE = {
    "sim": {"duration": 3.0},
    "estimate": {"model_error": 0.0, "mass_matrix": None},
    "friction": {"enabled": False},
    "controller": {"type": "pd_gravity", "stiffness": 50.0},
    "observers": [],
    "compensation": {"source": "none"},
}


@pytest.mark.parametrize("offset", [[0.0, 0.0, 0.0], [0.01, -0.01, 0.005]])
def test_holds_and_reaches_a_set_point_against_gravity(offset):
    log = simulate({**BASE, "trajectory": {"type": "setpoint", "offset": offset}})
    err = np.linalg.norm(log["x"] - log["x_des"], axis=2)[:, 0]
    assert err[-1] < 1e-5  # [m]
    assert np.abs(log["v"][-1]).max() < 1e-3  # [rad/s] at rest


def test_without_gravity_compensation_it_sags():
    log = simulate({**BASE, "estimate": {"model_error": 1.0, "mass_matrix": None},
                    "trajectory": {"type": "setpoint"}})
    err = np.linalg.norm(log["x"] - log["x_des"], axis=2)[:, 0]
    assert err[-1] > 1e-3  # [m]: ĝ = 0 leaves a steady-state offset


@pytest.mark.parametrize("kwargs", [{"stiffness": -1.0}, {"damping": [1.0, np.inf, 1.0]}])
def test_bad_gains_raise(kwargs):
    with pytest.raises(GainError):
        PDGravityController(**kwargs)


def test_controller_sections_come_from_the_registry():
    """Each controller module registers its section; no type means the impedance law (old
    configs keep loading); a key of the other controller or an unknown type is one error."""
    from phantom_ctrl.components import CONTROLLERS
    from phantom_ctrl.controllers.impedance import ImpedanceCfg
    from phantom_ctrl.controllers.pd_gravity import PDGravityCfg
    from phantom_ctrl.errors import ConfigError
    from phantom_ctrl.sim.config import parse_config

    assert {"impedance", "pd_gravity"} <= set(CONTROLLERS.names())  # and any new module's
    assert isinstance(parse_config({"controller": {"stiffness": 5.0}}).controller, ImpedanceCfg)
    assert isinstance(parse_config({"controller": {"type": "pd_gravity"}}).controller,
                      PDGravityCfg)
    import pytest

    with pytest.raises(ConfigError, match="null_space: unknown key"):
        parse_config({"controller": {"type": "pd_gravity", "null_space": {}}})
    with pytest.raises(ConfigError, match="unknown controller type; available: "):
        parse_config({"controller": {"type": "admittance"}})
