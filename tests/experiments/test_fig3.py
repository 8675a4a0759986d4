import numpy as np
import pytest

from phantom_ctrl.experiments.paper import fig3_observers as fig3
from phantom_ctrl.experiments.registry import parse_experiment
from phantom_ctrl.sim.config import read_yaml

CONFIG = "configs/fig3_observers.yaml"


@pytest.fixture(scope="module")
def result():
    raw = read_yaml(CONFIG)
    raw["base"]["sim"]["duration"] = 1.0
    _, base, params = parse_experiment(raw)
    return fig3.run(params, base)


def test_every_observer_tracks_the_payload(result):
    log = result.log
    j = result.joint
    # the 22 g weight along -y loads joint 2 at home: τ = Jᵀ(0, -m g, 0) = -l1·m·g
    assert j == 1
    assert log["tau_dist"][-1, 0, j] == pytest.approx(-0.215 * 0.022 * 9.81, rel=1e-3)
    for name, m in result.metrics.items():
        final = log[f"tau_hat_{name}"][-1, 0, j]
        assert final == pytest.approx(log["tau_dist"][-1, 0, j], rel=0.01), name
        assert abs(m.steady_state_error_Nm) < 1e-4
        # bandwidth-matched observers: 10-90 % rise in tens of ms, settled within 0.2 s
        assert 5.0 < m.rise_time_ms < 60.0, name
        assert m.settling_time_ms < 200.0, name


def test_estimates_are_zero_before_the_step(result):
    log = result.log
    before = log.t < result.t_step - 0.05
    for name in result.metrics:
        assert np.abs(log[f"tau_hat_{name}"][before]).max() < 1e-6


def test_table_has_units_and_all_observers(result):
    table = fig3.metrics_table(result)
    assert "[ms]" in table and "[N·m]" in table
    for name in ("ndob", "gmo", "eso", "eso_position", "dkf"):
        assert f"| {name} |" in table


def test_figure_names_every_observer_and_zooms_on_the_rise(result):
    from phantom_ctrl.viz.plots import display_name, pyplot

    fig = fig3.plot(result)
    ax_full, ax_zoom = fig.axes[0], fig.axes[1]
    labels = [t.get_text() for t in fig.legends[0].get_texts()]  # above the panels
    assert labels[1:] == [display_name(n) for n in result.metrics]  # from the config
    assert all("_" not in s for s in labels[1:])
    assert f"{len(result.metrics)} observers" in ax_full.get_title()
    lo, hi = ax_zoom.get_xlim()  # [ms] after the step: the rise fills the panel
    assert -20 < lo < 0 < hi < 150
    pyplot().close(fig)
