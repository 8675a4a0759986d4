"""Simulation: the batched 1 kHz engine, logs, configs and the CLI."""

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
