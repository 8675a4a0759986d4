"""Figs. 4, 5/6 and the learning curve, drawn from small synthetic results: what they show.

Each test checks mechanically what the picture must make visible: every joint where the claim
is about every joint, the NRMSE in the legend, the start-up transient kept out of the error
y-range (and said so), labels taken from the run rather than hard-coded.
"""

import numpy as np
import pytest

from phantom_ctrl.experiments import fig4_networks as fig4
from phantom_ctrl.experiments import fig5_fig6_model_error as fig56
from phantom_ctrl.experiments import learning_curve as lc
from phantom_ctrl.learning.separation import SeparationMetrics
from phantom_ctrl.log import RunLog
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
