import numpy as np
import pytest

from phantom_ctrl.errors import ConfigError
from phantom_ctrl.experiments.registry import parse_experiment
from phantom_ctrl.experiments.studies import hri_setpoint as hri
from phantom_ctrl.resources import config_dir
from phantom_ctrl.sim.config import read_yaml


def _raw(**params):
    raw = read_yaml(config_dir() / "hri_setpoint.yaml")
    raw["params"].update(params)
    return raw


@pytest.fixture(scope="module")
def result():
    # 80 s of trajectories and 48 s of holds: the worst yield of ours at ≥ 0.1 N is 0.89 of
    # F/K_m, its worst F̂ NRMSE 0.11 (160 s and 160 s: 0.92, 0.08)
    raw = _raw(n_train=8, train_duration=10.0, holds={"n_runs": 4, "duration": 12.0},
               model={"type": "bayesian", "max_epochs": 100, "random_state": 0})
    _, base, params = parse_experiment(raw)
    return hri.run(params, base)


def _print(result):
    print("\n" + hri.metrics_table(result))


def test_ours_yields_like_the_designed_impedance(result):
    _print(result)
    for m in result.metrics["fnn_both"]:
        assert m.off_axis_mm < 0.1 * m.expected_mm
        if m.magnitude_N >= 0.1:  # static friction dominates smaller pushes (see report)
            assert abs(m.displacement_ratio - 1.0) <= 0.15, m
        else:
            assert 0.5 < m.displacement_ratio < 1.0, m


def test_ndob_compensation_cancels_the_human(result):
    for m in result.metrics["ndob"]:
        assert abs(m.displacement_ratio) < 0.1, m


def test_paper_fnn_is_reported_and_yields(result):
    ms = result.metrics["fnn_traj"]
    assert len(ms) == len(result.params.pushes)
    assert all(0.3 < m.displacement_ratio < 1.15 for m in ms)


def test_sensorless_force_tracks_the_human_force(result):
    for m in result.metrics["fnn_both"]:
        if m.magnitude_N >= 0.1:
            assert m.force_nrmse <= 0.15, m
    log = result.logs["fnn_both"]
    plateau, _ = hri.hold_windows(result.params, log.t)
    assert not np.any(log["F_ext"][~plateau & (log.t < result.params.t_start)])


def test_holds_dataset_covers_zero_velocity(result):
    _, base, params = parse_experiment(_raw(holds={"n_runs": 2, "duration": 6.0}))
    holds = hri.collect_holds(params, base, run_offset=10)
    assert set(holds.runs) == {10, 11}
    assert np.all(holds.tau_ext == 0.0)  # free motion: only internal sources
    speed = np.linalg.norm(holds.X[:, 3:], axis=1)
    assert np.mean(speed < 1e-3) > 0.3  # a large share of the rows is at rest
    assert speed.max() < 0.1  # slow approaches
    assert result.train_rows["fnn_both"] > result.train_rows["fnn_traj"]


def test_written_outputs_and_report(result, tmp_path):
    summary = hri.write(result, tmp_path)
    assert "displacement" in summary
    for name in ("metrics.md", "metrics.json", "hri_setpoint.png", "model_fnn_both.joblib",
                 "condition_fnn_both_push1.parquet", "condition_ndob_push8.parquet"):
        assert (tmp_path / name).is_file(), name
    from phantom_ctrl.io.log import read_log

    log = read_log(tmp_path / "condition_fnn_both_push1.parquet")
    assert {"F_ext_hat", "F_ext", "tau_ext_hat"} <= set(log.signals)
    cols = log.columns()
    assert {"F_ext_hat_1", "F_ext_hat_2", "F_ext_hat_3"} <= set(cols)
    section = hri.report_section(result)
    assert section.startswith("## ") and "| condition |" in section
    for cond in hri.CONDITIONS:
        assert hri.LABELS[cond] in section


def test_config_validation():
    with pytest.raises(ConfigError, match="F/K_m"):
        _, base, params = parse_experiment(_raw(pushes=[{"direction": [1, 0, 0],
                                                         "magnitude": 0.5}]))
        hri.run(params, base, models={})
    with pytest.raises(ConfigError, match="params"):
        parse_experiment(_raw(duration=3.0))
    with pytest.raises(ConfigError, match="params.features"):
        parse_experiment(_raw(features=["q"]))


def test_figure_explains_the_grey_scoring_window(result):
    from phantom_ctrl.viz.plots import pyplot

    fig = hri.plot(result)
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert any(s.startswith("scoring window") for s in labels), labels
    pyplot().close(fig)
