"""The collision figures and table: the sweep in threshold order, every detector accounted for."""

from dataclasses import dataclass, field

import numpy as np

from phantom_ctrl.experiments.studies import collision_figures as cf
from phantom_ctrl.viz.plots import pyplot


@dataclass
class _Result:
    """The fields of a collision Result the figures and the table read."""

    metrics: dict
    roc: dict
    params: object = None
    reaction: dict = field(default_factory=dict)
    lowering: dict = field(default_factory=dict)


def _levels(delays):
    return {f"{P:g} N": {"n": 5, "detection_rate": 1.0, "median_delay_ms": d,
                         "p95_delay_ms": d, "missed_masked": 0, "missed_weak": 0}
            for P, d in delays.items()}


def _result():
    # a sweep that loops in the (false alarms, detection) plane, listed out of order
    looped = [(1.25, 24.0, 0.8), (0.6, 42.0, 0.5), (3.0, 12.0, 0.63), (1.0, 12.0, 0.63),
              (2.0, 12.0, 0.67)]
    good = [(2.0, 0.0, 0.7), (0.6, 48.0, 0.53), (1.5, 18.0, 0.8), (3.0, 0.0, 0.63)]
    metrics = {"separated": {"zero_false_alarm": False, "false_alarms_per_min_at_largest": 12.0},
               "std_scaled": {"zero_false_alarm": True, "threshold_multiplier": 2.0,
                              "levels": _levels({0.1: 31.0, 0.2: 23.0, 0.4: 14.0})}}
    return _Result(metrics, {"separated": looped, "std_scaled": good})


def test_sweep_is_drawn_in_threshold_order_with_the_operating_point():
    fig = cf.plot_roc(_result())
    top, bottom = fig.axes[:2]
    for ax in (top, bottom):
        drawn = [ln for ln in ax.get_lines() if len(ln.get_xdata()) > 1]
        assert len(drawn) == 2
        for line in drawn:  # threshold order: every curve can be followed left to right
            assert np.all(np.diff(line.get_xdata()) > 0)
    assert bottom.get_xlabel().startswith("threshold multiplier")
    rings = [ln for ln in top.get_lines() if len(ln.get_xdata()) == 1 and ln.get_xdata()[0] == 2.0]
    assert rings  # the std-scaled detector's operating point, at its multiplier
    labels = [t.get_text() for t in top.get_legend().get_texts()]
    assert "NDOB − NN (no threshold with 0 false alarms)" in labels
    pyplot().close(fig)


def test_a_detector_without_data_is_not_in_the_delay_legend_but_is_named_and_in_the_table():
    result = _result()
    fig = cf.plot_delay(result)
    ax = fig.axes[0]
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["NDOB − NN, threshold × σ"]
    assert any("NDOB − NN" in t.get_text() and "not drawn" in t.get_text() for t in ax.texts)
    fig.canvas.draw()
    assert [t.get_text() for t in ax.get_xticklabels()] == ["0.1", "0.2", "0.4"]  # plain
    pyplot().close(fig)
    text = cf.table(result)
    row = next(line for line in text.splitlines() if line.startswith("| separated |"))
    assert "no threshold of the sweep (×0.6–×3) had zero false alarms" in row
    assert "fewest: 12.0 /min at ×1" in row  # the fewest, at the lowest such multiplier
    assert "| std_scaled | 0.1 N | 100 | 31 |" in text
