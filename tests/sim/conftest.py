"""Shared helpers for the simulation tests, as fixtures (tests run with importlib mode)."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from phantom_ctrl.resources import config_dir
from phantom_ctrl.sim.build import build
from phantom_ctrl.sim.config import load_config

CONFIGS = config_dir()


def run_config(path: Path, *overrides: str):
    """Build and run a config file with ``--set``-style overrides; return its RunLog."""
    cfg = load_config(path, list(overrides))
    built = build(cfg)
    return built.simulation.run(built.q0, built.v0, rng=np.random.default_rng(cfg.sim.seed))


def built(path: Path, *overrides: str):
    """The Built (simulation, q0, v0) of a config file with overrides."""
    return build(load_config(path, list(overrides)))


def rel_change(a: np.ndarray, b: np.ndarray) -> float:
    """max |a − b| relative to the range (max − min) of the signal a."""
    return float(np.abs(a - b).max() / (a.max() - a.min()))


@pytest.fixture(scope="session")
def simh():
    """Helpers: config paths, ``run``, ``built``, ``rel_change`` and a fixture override."""
    return SimpleNamespace(
        configs=CONFIGS,
        figure_eight=CONFIGS / "figure_eight.yaml",
        exciting=CONFIGS / "exciting.yaml",
        # A plane 10 mm below the top of the figure-eight (which spans y0 ± R, R = 20 mm):
        # the reference runs 10 mm into a 2000 N/m obstacle once per period.
        fixture=(
            "disturbances=[{type: virtual_fixture, shape: halfspace, point: [0, 0.01, 0], "
            "normal: [0, -1, 0], stiffness: 2000, damping: 5}]"
        ),
        run=run_config,
        built=built,
        rel_change=rel_change,
    )


@pytest.fixture(scope="session")
def phantom():
    from phantom_ctrl.model.loading import load_phantom

    return load_phantom()
