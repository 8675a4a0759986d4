"""One palette: a signal or a method keeps its colour in every figure and in the 3D replay.

Each figure is drawn from a small synthetic result; every labelled line, patch or bar is
mapped to what it shows (its label) and its colour is checked against the palette. A figure
that draws a method in another method's colour, or the truth in a method's, fails.
"""

import numpy as np
import pytest
from matplotlib.colors import to_hex

from phantom_ctrl.experiments.paper import fig4_networks as fig4
from phantom_ctrl.experiments.paper import fig5_fig6_model_error as fig56
from phantom_ctrl.experiments.paper import fig7_virtual_fixture as fig7
from phantom_ctrl.experiments.paper import learning_curve as lc
from phantom_ctrl.experiments.studies import collision_figures as cf
from phantom_ctrl.io.log import RunLog
from phantom_ctrl.learn.figures import plot_heldout
from phantom_ctrl.learning.separation import SeparationMetrics
from phantom_ctrl.viz.palette import PALETTE, color, meshcat_color, method_key, shades
from phantom_ctrl.viz.plots import plot_separation, pyplot

T = np.linspace(0.0, 2.0, 201)
RNG = np.random.default_rng(0)


def _log(**extra):
    tau = 0.05 * np.sin(np.outer(T, [1.0, 2.0, 3.0]))[:, None, :]
    signals = {"tau_ext": tau, "tau_ext_hat": tau + 1e-3, "tau_hat_ndob": 1.2 * tau}
    return RunLog(T.copy(), {**signals, **extra})


def _metrics(v=0.05):
    a = np.full(3, v)
    return SeparationMetrics(a, a, np.ones(3), a, a)


def _colors(fig):
    """label → colours of every labelled artist of a figure (axes and figure legends)."""
    out: dict[str, set[str]] = {}
    for ax in fig.axes:
        for artist in [*ax.get_lines(), *ax.patches, *ax.collections]:
            label = artist.get_label()
            if not label or label.startswith("_"):
                continue
            c = artist.get_color() if hasattr(artist, "get_color") and not hasattr(
                artist, "get_facecolor") else artist.get_facecolor()
            c = np.atleast_2d(c)[0] if np.ndim(c) > 1 else c
            out.setdefault(label, set()).add(to_hex(c, keep_alpha=False))
    pyplot().close(fig)
    return out


def _meaning(label):
    """What a legend label stands for (its palette key)."""
    rules = [("true", "truth"), ("desired", "desired"), ("end effector", "actual"),
             ("obstacle", "obstacle"), ("|F_contact|", "force"), ("NDOB alone", "ndob"),
             ("estimate", "fnn"), ("τ̂_ext", "fnn"), ("fNN", "fnn"), ("cNN", "cnn"),
             ("NARX", "narx"), ("threshold × σ", "fnn_std"), ("NDOB − NN", "fnn"),
             ("observer alone", "ndob"), ("identified + network", "fnn"),
             ("identified model", "identified"), ("±2σ", "fnn")]
    return next((key for text, key in rules if text in label), None)


def _check(fig):
    seen = _colors(fig)
    checked = 0
    for label, colors in seen.items():
        key = _meaning(label)
        if key is not None:
            assert colors == {color(key)}, (label, colors, color(key))
            checked += 1
    assert checked >= 2, seen
    return seen


def test_palette_is_one_to_one_and_names_resolve():
    assert len(set(PALETTE.values())) == len(PALETTE)  # no colour means two things
    for alias, key in (("observer", "ndob"), ("separated", "fnn"), ("urdf", "ndob"),
                       ("identified+network", "fnn"), ("fNN", "fnn"), ("NARX", "narx")):
        assert method_key(alias) == key
    with pytest.raises(KeyError, match="known"):
        color("no such method")
    tones = shades("fnn", 4)
    assert len(set(tones)) == 4 and color("fnn") not in {color(k) for k in PALETTE
                                                          if k != "fnn"}


def test_3d_replay_uses_the_palette():
    from phantom_ctrl.viz.scene import COLORS

    for key in ("actual", "desired", "obstacle", "force", "robot"):
        assert COLORS[key] == meshcat_color(key)


def test_every_figure_draws_each_signal_and_method_in_its_colour():
    sets = ("figure_eight", "exciting")
    r4 = fig4.Fig4Result({m: {s: _log() for s in sets} for m in ("fNN", "cNN", "NARX")},
                         {m: {s: _metrics() for s in sets} for m in ("fNN", "cNN", "NARX")},
                         {m: 1.0 for m in ("fNN", "cNN", "NARX")})
    seen = _check(fig4.plot(r4, joint=0))
    assert {"true τ_ext", "fNN (5.0 %)", "NARX"} <= set(seen)
    _check(plot_separation({"figure_eight": _log()}))
    logs = {e: {s: _log() for s in sets} for e in (0.0, 0.1, 1.0)}
    r56 = fig56.ModelErrorResult(logs, {e: {} for e in logs}, {e: {} for e in logs}, 0.1, logs)
    seen = _colors(fig56.plot(r56, "exciting"))
    assert seen["true τ_ext"] == {color("truth")}
    assert seen["e = 0 %"] | seen["e = 100 %"] <= set(shades("fnn", 3))  # the fNN's shades
    curve = lc.LearningCurveResult({n: {s: _metrics() for s in sets} for n in (1, 2)},
                                   {1: 1.0, 2: 1.0}, 10.0)
    assert set().union(*_colors(lc.plot(curve)).values()) == {color("fnn")}


def _fig7_result():
    x = np.stack([0.01 * np.sin(2 * T), 0.02 * np.sin(T), 0 * T], 1)[:, None]
    F = np.zeros_like(x)
    F[50:80, 0, 1] = -1.0
    log = _log(x=x, x_des=x, F_contact=F)
    return fig7.Fig7Result({(c, False): log for c in ("ndob", "fnn")}, fig7.Params(), 2000.0)


def test_fig7_paths_force_and_obstacle_match_the_3d_replay():
    seen = _check(fig7.plot(_fig7_result()))
    for label in ("desired", "end effector", "|F_contact|", "estimate τ̂_NDOB − NN"):
        assert label in seen, label
    assert any(lab.startswith("obstacle") for lab in seen)


def test_detectors_and_learn_stages_keep_their_colours():
    roc = {k: [(m, 10.0 / m, 0.5) for m in (0.8, 1.0, 2.0)] for k in
           ("observer", "separated", "std_scaled")}

    class R:  # the collision result, as far as the figures read it
        params = None
        metrics = {k: {} for k in roc}
        reaction: dict = {}
        lowering: dict = {}

    R.roc = roc
    seen = _check(cf.plot_roc(R))
    assert len([lab for lab in seen if _meaning(lab)]) == 3
    res = {k: RNG.normal(0, 0.1, (50, 2)) for k in ("urdf", "identified",
                                                    "identified+network", "std")}
    rms = {k: [0.1, 0.2] for k in res}
    _check(plot_heldout(np.arange(50) * 1e-3, res, rms))
