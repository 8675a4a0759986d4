"""Config loading: overrides, validation errors that name the key, shipped configs."""

from __future__ import annotations

import pytest
import yaml

from phantom_ctrl.errors import ConfigError
from phantom_ctrl.sim.config import SimConfig, apply_overrides, load_config, parse_config


def shipped_simulation_configs():

    from phantom_ctrl.resources import config_dir

    folder = config_dir()
    paths = sorted(folder.glob("*.yaml"))
    assert paths
    # Other entry points' configs: experiments (`experiment:`), sweeps (`base:` + grid) and
    # `python -m identification` (`regressor:`), `python -m phantom_ctrl.learn` (`topic:`);
    # everything else is one simulation.
    others = {"experiment", "base", "regressor", "topic"}
    sims = [p for p in paths if not others & set(yaml.safe_load(p.read_text()) or {})]
    assert len(sims) >= 4
    return sims


@pytest.mark.parametrize("path", shipped_simulation_configs(), ids=lambda p: p.stem)
def test_every_shipped_simulation_config_validates(path):
    cfg = load_config(path)
    assert isinstance(cfg, SimConfig)
    assert cfg.sim.duration > 0


def test_set_overrides_the_file(simh):
    cfg = load_config(simh.figure_eight, ["sim.duration=2", "trajectory.R=0.01"])
    assert cfg.sim.duration == 2.0 and cfg.trajectory.R == 0.01
    assert load_config(simh.figure_eight).sim.duration == 20.0


def test_overrides_create_missing_sections():
    raw = apply_overrides({}, ["sim.substeps=4", "estimate.model_error=0.2"])
    assert raw == {"sim": {"substeps": 4}, "estimate": {"model_error": 0.2}}


@pytest.mark.parametrize(
    "raw, key",
    [
        ({"sim": {"durration": 1}}, "sim.durration"),
        ({"sim": {"duration": "x"}}, "sim.duration"),
        ({"sim": {"duration": 0}}, "sim.duration"),
        ({"sim": {"substeps": 0}}, "sim.substeps"),
        ({"estimate": {"model_error": 1.5}}, "estimate.model_error"),
        ({"trajectory": {"type": "spiral"}}, "trajectory"),
        ({"disturbances": [{"type": "virtual_fixture", "stiffness": -1}]}, "disturbances.0"),
        ({"bogus": 1}, "bogus"),
    ],
)
def test_invalid_values_name_the_key(raw, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.").replace("[", r"\[")):
        parse_config(raw)


@pytest.mark.parametrize("item", ["sim.duration", "=3", "sim.duration=[1,"])
def test_bad_set_syntax_is_a_config_error(item):
    with pytest.raises(ConfigError, match="--set"):
        apply_overrides({}, [item])


def test_resolved_config_round_trips():
    cfg = parse_config({"sim": {"duration": 1.5}})
    assert parse_config(cfg.model_dump(mode="json")) == cfg
