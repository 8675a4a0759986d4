"""The experiments' figures, drawn from small synthetic results: what they show.

Each test checks mechanically what the picture must make visible: every joint where the claim
is about every joint, the NRMSE in the legend, the start-up transient kept out of the error
y-range (and said so), labels taken from the run rather than hard-coded.
"""

import numpy as np
import pytest

from phantom_ctrl.experiments.paper import fig4_networks as fig4
from phantom_ctrl.experiments.paper import fig5_fig6_model_error as fig56
from phantom_ctrl.experiments.paper import learning_curve as lc
from phantom_ctrl.io.log import RunLog
from phantom_ctrl.learning.separation import SeparationMetrics
from phantom_ctrl.viz.plots import CLIPPED_NOTE, pyplot

N = 3
T = np.linspace(0.0, 4.0, 401)


def _log(error_Nm, rng):
    """A log whose τ̂_ext is the truth plus a small error and a start-up spike at t = 0."""
    tau = 0.05 * np.sin(np.outer(T, [1.0, 2.0, 3.0]))
    err = error_Nm * rng.standard_normal(tau.shape)
    err[:3] += 0.04
    return RunLog(T.copy(), {"tau_ext": tau[:, None, :], "tau_ext_hat": (tau + err)[:, None, :]})


def _metrics(nrmse):
    v = np.asarray(nrmse, dtype=float)
    return SeparationMetrics(v, v, np.ones(N), v, v)


@pytest.fixture(scope="module")
def rng():
    return np.random.default_rng(0)


def _close(fig):
    pyplot().close(fig)


def _error_axes_are_clipped(axes, spike=0.04):
    for ax in axes:
        lo, hi = ax.get_ylim()
        assert hi < spike / 2, hi  # the start-up spike does not set the range
        assert CLIPPED_NOTE.format(skip=0.2) in [t.get_text() for t in ax.texts]


def test_fig4_shows_every_joint_with_each_models_nrmse(rng):
    sets = ("figure_eight", "exciting")
    nrmse = {"fNN": [0.03, 0.01, 0.04], "cNN": [0.03, 0.02, 0.04], "NARX": [0.13, 0.027, 0.14]}
    result = fig4.Fig4Result(
        logs={m: {s: _log(0.002, rng) for s in sets} for m in nrmse},
        metrics={m: {s: _metrics(v) for s in sets} for m, v in nrmse.items()},
        train_seconds={m: 1.0 for m in nrmse},
    )
    fig = fig4.plot(result)
    axes = np.array(fig.axes[: 2 * N * len(sets)]).reshape(2 * N, len(sets))
    for j in range(N):
        assert axes[2 * j, 0].get_ylabel().startswith(f"joint {j + 1} ")
        labels = [t.get_text() for t in axes[2 * j, 0].get_legend().get_texts()]
        for model, v in nrmse.items():
            assert f"{model} ({100 * v[j]:.1f} %)" in labels
    _error_axes_are_clipped(axes[1::2].ravel())
    _close(fig)
    one = fig4.plot(result, joint=1)  # one joint on request
    assert len(one.axes) == 2 * len(sets) and one.axes[0].get_ylabel().startswith("joint 2 ")
    _close(one)


@pytest.mark.parametrize("test_set, number", [("figure_eight", 5), ("exciting", 6)])
def test_fig5_fig6_error_panel_is_not_set_by_the_startup_spike(rng, test_set, number):
    levels = (0.0, 0.1, 0.5, 1.0)
    result = fig56.ModelErrorResult(
        logs={e: {s: _log(0.002 * (1 + e), rng) for s in ("figure_eight", "exciting")}
              for e in levels},
        metrics={e: {} for e in levels}, fixed={},
    )
    fig = fig56.plot(result, test_set)
    assert f"Fig. {number}" in fig.axes[0].get_title()
    _error_axes_are_clipped([fig.axes[1]])
    _close(fig)


@pytest.mark.parametrize("duration", [10.0, 20.0])
def test_learning_curve_names_the_runs_trajectory_length_and_ticks_the_sizes(duration):
    sizes = [1, 2, 4, 8]
    metrics = {n: {s: _metrics([0.3 / n] * N) for s in ("figure_eight", "exciting")}
               for n in sizes}
    result = lc.LearningCurveResult(metrics, {n: 1.0 for n in sizes}, duration)
    fig = lc.plot(result)
    ax = fig.axes[0]
    assert f"({duration:g} s each)" in ax.get_xlabel()
    fig.canvas.draw()
    assert list(ax.get_xticks()) == sizes
    assert [t.get_text() for t in ax.get_xticklabels()] == [str(s) for s in sizes]
    _close(fig)


def _legends_clear_of_the_axes(fig):
    """No legend lies over any axes (data) of the figure."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend()]
    assert legends
    for legend in legends:
        box = legend.get_window_extent(renderer).padded(-1.0)
        for ax in fig.axes:
            assert not box.overlaps(ax.get_window_extent(renderer)), ax.get_title()


def test_fig5_fig6_show_the_network_trained_once_where_the_error_shows(rng):
    levels = (0.0, 0.1, 0.5, 1.0)
    logs = {e: {s: _log(0.002, rng) for s in ("figure_eight", "exciting")} for e in levels}
    fixed = {e: {s: _log(0.002 + 0.01 * e, rng) for s in ("figure_eight", "exciting")}
             for e in levels}
    result = fig56.ModelErrorResult(logs, {e: {} for e in levels}, {e: {} for e in levels},
                                    0.1, fixed)
    fig = fig56.plot(result, "figure_eight")
    (a, b, c) = fig.axes[:3]
    assert "trained once at e = 10 %" in c.get_title(loc="left")
    assert len(c.get_lines()) == len(levels) and b.get_ylim() == c.get_ylim()  # one scale
    _legends_clear_of_the_axes(fig)
    _close(fig)


def test_fig3_and_fig7_legends_leave_the_data_free_and_fig7_says_its_scales_differ():
    from phantom_ctrl.experiments.paper import fig3_observers as fig3
    from phantom_ctrl.experiments.paper import fig7_virtual_fixture as fig7
    from phantom_ctrl.experiments.paper.step_metrics import StepMetrics

    names = ("ndob", "gmo", "eso", "eso_position", "dkf")
    truth = np.where(T > 0.5, -0.05, 0.0)[:, None, None] * np.ones((1, 1, 3))
    log = RunLog(T.copy(), {"tau_dist": truth, **{f"tau_hat_{k}": truth * 0.9 for k in names}})
    fig = fig3.plot(fig3.Fig3Result(log, 1, 0.5, {k: StepMetrics(1, 1, 0, 0) for k in names}))
    _legends_clear_of_the_axes(fig)
    _close(fig)
    x = np.stack([0.01 * np.sin(2 * T), 0.02 * np.sin(T), 0 * T], 1)[:, None]
    tau = np.zeros((T.size, 1, 3))
    logs = {}
    for cond, k in (("ndob", 36.0), ("fnn", 1.0)):
        F = np.zeros_like(x)
        F[100:200, 0, 1] = -0.1 * k
        tau[100:200, 0, 1] = -0.04 * k
        logs[(cond, False)] = RunLog(T.copy(), {"x": x, "x_des": x, "F_contact": F,
                                                "tau_ext": tau.copy(), "tau_ext_hat": tau.copy()})
    fig = fig7.plot(fig7.Fig7Result(logs, fig7.Params(), 2000.0))
    _legends_clear_of_the_axes(fig)
    bottom = fig.axes[4:6]
    assert all("not shared" in ax.get_title(loc="left") and "36×" in ax.get_title(loc="left")
               for ax in bottom)
    _close(fig)


def test_sensing_figure_shows_the_level_that_diverged():
    from phantom_ctrl.experiments.studies import sensing

    m = {"figure_eight": _metrics([0.05] * N), "exciting": _metrics([0.06] * N)}
    result = sensing.SensingResult({"ideal": None, "realistic": None, "10× coarser": None},
                                   {"ideal": m, "realistic": m}, {}, {"10× coarser": "boom"})
    fig = sensing.plot(result)
    ax = fig.axes[0]
    assert [t.get_text() for t in ax.get_xticklabels()] == list(result.sensors)
    assert any("diverged" in t.get_text() for t in ax.texts)
    _close(fig)


def test_hri_full_compliance_line_is_inside_the_axes():
    from phantom_ctrl.experiments.studies import hri_setpoint as hri

    params = hri.Params()
    t = np.linspace(0.0, params.duration, 300)
    F = np.zeros((t.size, 1, 3))
    F[:, 0, 0] = 0.2
    x = np.zeros((t.size, 1, 3))
    x[:, 0, 0] = 0.0267
    log = RunLog(t, {"x": x, "x_des": 0 * x, "F_ext": F, "F_ext_hat": F})
    push = hri.PushMetrics(np.array([1.0, 0, 0]), 0.2, 26.7, 1.0, 0.0, 0.0)
    result = hri.HriResult(params, {"ndob": log, "fnn_traj": log}, {},
                           {"ndob": [push], "fnn_traj": [push]}, {}, 0.0, np.eye(3))
    fig = hri.plot(result)
    for ax in fig.axes[:2]:
        lo, hi = ax.get_ylim()
        assert hi > 1.05 and lo < 0  # F/K_m = 1 and the full displacement clear of the frame
    _legends_clear_of_the_axes(fig)
    _close(fig)


def test_a_quick_figure_says_so_under_it(tmp_path):
    from PIL import Image

    from phantom_ctrl.reproduce import QUICK_NOTE
    from phantom_ctrl.viz.plots import figure_note, save_figure

    fig, ax = pyplot().subplots()
    ax.plot([0, 1], [0, 1])
    save_figure(fig, tmp_path / "f.png", note=QUICK_NOTE)
    assert figure_note(fig) == QUICK_NOTE and "quick" in QUICK_NOTE
    image = Image.open(tmp_path / "f.png")
    assert image.mode == "RGBA" and image.text["Comment"] == QUICK_NOTE  # lossless, marked
