"""``simulate(config)``: run what a simulation config describes and return its log."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from phantom_ctrl.io.log import RunLog
from phantom_ctrl.sim.build import build
from phantom_ctrl.sim.config import SimConfig, load_config, parse_config

__all__ = ["simulate", "resolve_config"]


def resolve_config(config: SimConfig | dict | str | Path) -> SimConfig:
    """Accept a SimConfig, a raw mapping or a YAML path."""
    if isinstance(config, SimConfig):
        return config
    if isinstance(config, dict):
        return parse_config(config)
    return load_config(config)


def simulate(config: SimConfig | dict | str | Path, residual_model: Any = None) -> RunLog:
    """Run the simulation a config describes (one run or a batch) and return its RunLog.

    Args:
        config: A SimConfig, a raw mapping, or a path to a YAML file.
        residual_model: Optional fitted τ_int regressor (logged as ``tau_nn``).
    """
    from phantom_ctrl import __version__

    cfg = resolve_config(config)
    meta = {"config": cfg.model_dump(mode="json"), "version": __version__}
    built = build(cfg, residual_model=residual_model, metadata=meta)
    rng = np.random.default_rng(cfg.sim.seed)
    return built.simulation.run(built.q0, built.v0, rng=rng)
