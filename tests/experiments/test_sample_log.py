"""The sample logs' experiment: what it accepts (the full run is docs/learn_from_logs.md's,
checked against the shipped logs in tests/test_doc_snippets.py)."""

import pytest

from phantom_ctrl.errors import ConfigError
from phantom_ctrl.experiments.registry import parse_experiment
from phantom_ctrl.experiments.studies import sample_log
from phantom_ctrl.resources import config_dir
from phantom_ctrl.sim.config import parse_config, read_yaml


def _shipped():
    _, base, params = parse_experiment(read_yaml(config_dir() / "sample_log.yaml"))
    return base, params


def test_the_shipped_config_logs_two_exciting_runs_every_period():
    base, params = _shipped()
    cfg = sample_log._config(params, base)
    assert cfg.sim.log_every == 1 and cfg.sim.duration == params.duration == 2.0
    assert cfg.trajectory.type == "exciting" and cfg.trajectory.n_runs == 2
    assert cfg.compensation.source == "observer" and not cfg.disturbances


@pytest.mark.parametrize("change, message", [
    ({"trajectory": {"type": "figure_eight"}}, "type: exciting"),
    ({"disturbances": [{"type": "payload", "mass": 0.02}]}, "free motion"),
])
def test_a_base_that_is_not_free_exciting_motion_is_refused(change, message):
    base, params = _shipped()
    raw = dict(base.model_dump(mode="json"), **change)
    with pytest.raises(ConfigError, match=message):
        sample_log._config(params, parse_config(raw))


def test_params_are_checked():
    with pytest.raises(ConfigError):
        parse_config({"duration": 0.2}, sample_log.Params)
