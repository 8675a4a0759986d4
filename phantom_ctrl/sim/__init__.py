"""Simulation: the batched 1 kHz engine, configs and building a simulation.

The compiled core (the Numba loop, its lowering and its driver) is :mod:`phantom_ctrl.sim.core`;
a core module's former path still imports as ``from phantom_ctrl.sim import <name>`` (with a
DeprecationWarning).
"""

import importlib as _importlib
import warnings as _warnings
from typing import Any as _Any

from phantom_ctrl.log import RunLog, read_log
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


_CORE = ("kernel", "kernel_observers", "plant_step", "lowering", "compiled")


def __getattr__(name: str) -> _Any:
    """A module of :mod:`phantom_ctrl.sim.core` by its name before the core had its folder."""
    if name not in _CORE:
        raise AttributeError(f"module 'phantom_ctrl.sim' has no attribute {name!r}")
    _warnings.warn(f"phantom_ctrl.sim.{name} moved to phantom_ctrl.sim.core.{name}",
                   DeprecationWarning, stacklevel=2)
    return _importlib.import_module(f"phantom_ctrl.sim.core.{name}")
