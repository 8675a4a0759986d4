import numpy as np
import pytest

from phantom_ctrl.experiments.paper import fig7_virtual_fixture as fig7
from phantom_ctrl.experiments.registry import parse_experiment
from phantom_ctrl.sim.config import read_yaml


@pytest.fixture(scope="module")
def result():
    raw = read_yaml("configs/fig7_virtual_fixture.yaml")
    raw["params"].update(n_train=8, train_duration=10.0, duration=3.0,
                         model={"type": "bayesian", "max_epochs": 100, "random_state": 0})
    _, base, params = parse_experiment(raw)
    return fig7.run(params, base)


def test_ndob_drives_into_the_obstacle_fnn_stays_compliant(result):
    k = result.stiffness_Npm
    ndob = fig7.contact_metrics(result.logs[("ndob", False)], k)
    fnn = fig7.contact_metrics(result.logs[("fnn", False)], k)
    print(f"\npeak contact force: NDOB {ndob['peak_contact_force_N']:.3f} N, "
          f"fNN {fnn['peak_contact_force_N']:.3f} N")
    assert ndob["peak_contact_force_N"] >= 10 * fnn["peak_contact_force_N"]
    # compliant: of the order of K_m times the commanded penetration
    log = result.logs[("fnn", False)]
    p = result.params
    depth_cmd = np.max((log["x_des"][:, 0] - np.array(p.point)) @ -np.array(p.normal))
    K_m = 7.5
    assert 0.2 * K_m * depth_cmd < fnn["peak_contact_force_N"] < 5 * K_m * depth_cmd


def test_saturation_limits_the_ndob_contact_force(result):
    k = result.stiffness_Npm
    free = fig7.contact_metrics(result.logs[("ndob", False)], k)
    sat = fig7.contact_metrics(result.logs[("ndob", True)], k)
    assert sat["peak_contact_force_N"] < free["peak_contact_force_N"]
    # joint-2 effort limit 0.32 N·m over the 0.215 m upper arm bounds the push (plus damping)
    assert sat["peak_contact_force_N"] < 0.32 / 0.215 * 1.2


def test_contact_force_projects_mainly_on_joint_2(result):
    tau = result.logs[("ndob", False)]["tau_ext"][:, 0]
    assert np.abs(tau[:, 1]).max() > 10 * max(np.abs(tau[:, 0]).max(), np.abs(tau[:, 2]).max())


def test_written_outputs(result, tmp_path):
    fig7.write(result, tmp_path)
    for name in ("condition_ndob.parquet", "condition_fnn.parquet", "metrics.md",
                 "fig7_virtual_fixture.png", "fig7_virtual_fixture_saturated.png"):
        assert (tmp_path / name).is_file(), name
    from phantom_ctrl.io.log import read_log

    log = read_log(tmp_path / "condition_ndob.parquet")
    assert "F_contact" in log.signals
    table = (tmp_path / "metrics.md").read_text()
    assert "[N]" in table and "[mm]" in table


def test_figure_shows_the_8_at_equal_scale_and_the_force_ratio(result):
    from phantom_ctrl.viz.plots import pyplot

    fig = fig7.plot(result)
    axes = np.array(fig.axes).reshape(3, 2)
    for ax in axes[0]:
        assert ax.get_aspect() == 1.0  # equal aspect: the "8" stays an 8
        assert any("obstacle: y > 10 mm" == t.get_text()  # from the params, not hard-coded
                   for t in fig.legends[0].get_texts())
    assert all(ax.get_yscale() == "log" for ax in axes[1])
    assert axes[1, 0].get_ylim() == axes[1, 1].get_ylim()  # one force axis for both
    k = result.stiffness_Npm
    peaks = [fig7.contact_metrics(result.logs[(c, False)], k)["peak_contact_force_N"]
             for c in ("ndob", "fnn")]
    note = [t.get_text() for t in axes[1, 0].texts]
    assert any(f"ratio {peaks[0] / peaks[1]:.0f}×" in s for s in note), note
    # the estimate, not only the truth, in the one legend above the panels
    assert "estimate τ̂_NDOB − NN" in [t.get_text() for t in fig.legends[0].get_texts()]
    pyplot().close(fig)
