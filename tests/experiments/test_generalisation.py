"""Generalisation experiment at a small size: the std and the warning follow the domain."""

import numpy as np
import pytest

from phantom_ctrl.experiments import generalisation as gen
from phantom_ctrl.experiments.registry import parse_experiment
from phantom_ctrl.sim.config import read_yaml


@pytest.fixture(scope="module")
def result():
    raw = read_yaml("configs/generalisation.yaml")
    raw["params"].update(n_train=4, train_duration=6.0, test_duration=6.0, remedy_n_train=2,
                         speeds=[1.0, 4.0])
    raw["params"]["model"].update(max_epochs=30)
    _, base, params = parse_experiment(raw)
    return gen.run(params, base)


def test_faster_motion_raises_the_std_and_is_flagged(result):
    unc = result.uncertainty["paper"]
    slow, fast = unc["figure-eight 1×"], unc["figure-eight 4×"]
    assert np.all(fast.mean_std_Nm > slow.mean_std_Nm)
    assert fast.ood_fraction > max(slow.ood_fraction, gen.OOD_WARN_FRACTION)


def test_summary_warns_once_per_flagged_test(result, tmp_path):
    summary = gen.write(result, tmp_path)
    warned = [line for line in summary.splitlines() if "warning:" in line]
    flagged = sum(u.ood_fraction > gen.OOD_WARN_FRACTION
                  for d in result.uncertainty.values() for u in d.values())
    assert len(warned) == flagged >= 1
    assert "out of domain [% of samples]" in (tmp_path / "metrics.md").read_text()
