"""Link contacts: exact lowering (true q, NumPy engine) vs the compiled reference lowering."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from phantom_ctrl.disturbances.collisions import lowering_error
from phantom_ctrl.errors import ConfigError
from phantom_ctrl.experiments import collision_detection as cd
from phantom_ctrl.experiments.collision_reaction import with_sections
from phantom_ctrl.experiments.registry import parse_experiment
from phantom_ctrl.sim.build import build
from phantom_ctrl.sim.run import simulate


def _cfg(lowering: str, engine: str):
    raw = yaml.safe_load((Path(cd.__file__).parents[2] / "configs" /
                          "collision_detection.yaml").read_text())
    _, base, params = parse_experiment(raw)
    coll = dict(cd._collisions(params), count=4, gap=[0.05, 0.1], duration=[0.1, 0.2],
                peak_force=[5.0], lowering=lowering)
    cfg = cd._free(params, base, 1, 7, 1.2, [coll])
    return with_sections(cfg, sim=dict(cfg.sim.model_dump(), engine=engine))


def test_exact_lowering_is_not_compiled():
    with pytest.raises(ConfigError, match="lowering"):
        simulate(_cfg("exact", "compiled"))


def test_reference_lowering_error_is_measured_and_exact_has_none():
    errors = {}
    for lowering, engine in (("exact", "auto"), ("reference", "auto")):
        cfg = _cfg(lowering, engine)
        coll = build(cfg).simulation.disturbances[0]
        log = simulate(cfg)
        assert np.abs(log["tau_ext"]).max() > 0.1  # contacts acted [N·m]
        errors[lowering] = lowering_error(coll, log.t, log["q"][:, 0], log["tau_ext"][:, 0])
    assert np.nanmax(errors["exact"]) < 1e-9  # the NumPy engine used J_site(q_true)
    # the reference configuration differs from the true one by the tracking error
    assert 1e-6 < np.nanmax(errors["reference"]) < 1.0
