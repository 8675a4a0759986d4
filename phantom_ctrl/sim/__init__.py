"""Simulation: the batched 1 kHz engine, configs and building a simulation.

The compiled core (the Numba loop, its lowering and its driver) is :mod:`phantom_ctrl.sim.core`;
a former module path still imports (``phantom_ctrl.moved``, with a DeprecationWarning). Reading
and writing files is :mod:`phantom_ctrl.io`, the command line :mod:`phantom_ctrl.commands`.
"""

from phantom_ctrl.io.log import RunLog, read_log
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
