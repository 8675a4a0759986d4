"""Generalisation experiment at a small size: the std and the warning follow the domain."""

import numpy as np
import pytest

from phantom_ctrl.experiments.registry import parse_experiment
from phantom_ctrl.experiments.studies import generalisation as gen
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


def test_the_4x_figure_eight_is_flagged_by_its_acceleration_the_paper_s_is_not(result, tmp_path):
    """The 4× figure-eight's inputs stay inside the training range; its q̈ (16×) does not:
    the acceleration check flags it and the report warns, naming the check; the paper's
    figure-eight (in domain) is flagged below the warning fraction, with no warning."""
    unc = result.uncertainty["paper"]
    slow, fast = unc["figure-eight 1×"], unc["figure-eight 4×"]
    assert fast.ood_acc_fraction > gen.OOD_WARN_FRACTION >= slow.ood_fraction
    assert slow.ood_acc_fraction == 0.0
    lines = gen.write(result, tmp_path).splitlines()
    warned = [line for line in lines if line.startswith("paper model: warning: figure-eight 4×")]
    assert len(warned) == 1 and "joint acceleration above the training range" in warned[0]
    assert not any("warning: figure-eight 1×" in line for line in lines)
