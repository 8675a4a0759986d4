"""The paper's setup at full size (38 x 20 s, e = 10 %): the issue's acceptance numbers."""

import numpy as np
import pytest

from phantom_ctrl.experiments.paper import fig4_networks as fig4
from phantom_ctrl.experiments.registry import parse_experiment
from phantom_ctrl.sim.config import read_yaml

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def result():
    _, base, params = parse_experiment(read_yaml("configs/fig4_networks.yaml"))
    assert params.n_train == 38 and params.train_duration == 20.0
    assert params.model_error == pytest.approx(0.1)
    # The NARX is checked for being reported in closed loop, not for an accuracy (0.14 N·m at
    # the shipped 100 epochs): 20 epochs run the same branches at a fifth of its training.
    return fig4.run(params.model_copy(update={"narx_max_epochs": 20}), base)


def _aggregate(m, attr):
    # RMS over joints of the per-joint RMSE
    return float(np.sqrt(np.mean(np.square(getattr(m, attr)))))


@pytest.mark.parametrize("test_set", ["figure_eight", "exciting"])
def test_fnn_separates_external_disturbance(result, test_set):
    m = result.metrics["fNN"][test_set]
    print(f"\n{test_set}: fNN NRMSE {np.round(100 * m.nrmse, 2)} %, "
          f"NDOB alone {np.round(100 * m.baseline_nrmse, 2)} %")
    significant = m.rms_true_Nm > 1e-3  # N·m: joints with a non-negligible external torque
    assert significant.sum() >= 2
    assert np.all(m.nrmse[significant] <= 0.10)
    # overall at least 3x better than the NDOB alone, and better on every joint
    assert _aggregate(m, "rmse_Nm") * 3 <= _aggregate(m, "baseline_rmse_Nm")
    assert np.all(m.rmse_Nm < m.baseline_rmse_Nm)


@pytest.mark.parametrize("test_set", ["figure_eight", "exciting"])
def test_fnn_and_cnn_agree_within_25_percent(result, test_set):
    f = _aggregate(result.metrics["fNN"][test_set], "rmse_Nm")
    c = _aggregate(result.metrics["cNN"][test_set], "rmse_Nm")
    print(f"\n{test_set}: fNN RMSE {f:.2e} N·m, cNN RMSE {c:.2e} N·m, "
          f"NARX RMSE {_aggregate(result.metrics['NARX'][test_set], 'rmse_Nm'):.2e} N·m")
    assert abs(f - c) <= 0.25 * min(f, c)


def test_narx_is_reported_in_closed_loop(result):
    for test_set, m in result.metrics["NARX"].items():
        assert np.all(np.isfinite(m.rmse_Nm)), test_set
    table = fig4.metrics_table(result)
    assert "| NARX |" in table and "| NDOB alone |" in table


def test_fnn_std_covers_the_held_out_exciting_error(result):
    from phantom_ctrl.learning.uncertainty import score_uncertainty

    log = result.logs["fNN"]["exciting"]
    u = score_uncertainty(log, skip_s=0.2)
    m = result.metrics["fNN"]["exciting"]
    print(f"\nexciting: within ±1σ {np.round(100 * u.coverage_1sigma, 1)} %, "
          f"±2σ {np.round(100 * u.coverage_2sigma, 1)} %, out of domain "
          f"{100 * u.ood_fraction:.1f} %")
    reached = m.rms_true_Nm > 1e-3  # N·m: joints the external torque reaches
    assert reached.sum() >= 2
    assert np.all(u.coverage_2sigma[reached] >= 0.80)
    assert np.all(u.coverage_1sigma < u.coverage_2sigma)
