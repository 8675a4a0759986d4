"""Simulation: the batched 1 kHz engine, configs and building a simulation.

The compiled core (the Numba loop, its lowering and its driver) is :mod:`phantom_ctrl.sim.core`;
a core module's former path still imports as ``from phantom_ctrl.sim import <name>`` (with a
DeprecationWarning).
"""

from phantom_ctrl.log import RunLog, read_log
from phantom_ctrl.moved import moved_modules
from phantom_ctrl.sim.config import SimConfig, load_config, parse_config
from phantom_ctrl.sim.engine import SimSettings, Simulation
from phantom_ctrl.sim.run import simulate

__all__ = [
    "SimConfig",
    "SimSettings",
    "Simulation",
    "RunLog",
    "load_config",
    "parse_config",
    "read_log",
    "simulate",
]


__getattr__ = moved_modules(__name__, dict.fromkeys(
    ("kernel", "kernel_observers", "plant_step", "lowering", "compiled"), "core"))
