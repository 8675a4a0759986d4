"""The learn folder's picture: every stage of a joint on one shared axis."""

import numpy as np

from phantom_ctrl.learn.figures import STAGE_LABELS, plot_heldout
from phantom_ctrl.viz.plots import pyplot


def test_each_joint_has_one_axis_with_the_observer_the_identified_model_and_the_network():
    rng = np.random.default_rng(0)
    t = np.arange(200) * 1e-3
    res = {"urdf": rng.normal(0, 2.0, (200, 3)), "identified": rng.normal(0, 0.05, (200, 3)),
           "identified+network": rng.normal(0, 0.04, (200, 3)),
           "std": np.full((200, 3), 5.0)}  # a wide band must not set the range
    rms = {k: np.sqrt(np.mean(v**2, axis=0)).tolist() for k, v in res.items()}
    fig = plot_heldout(t, res, rms)
    assert len(fig.axes) == 3  # one axis per joint, no zoomed second column
    for i, ax in enumerate(fig.axes):
        labels = [ln.get_label() for ln in ax.get_lines() if not ln.get_label().startswith("_")]
        assert labels == [STAGE_LABELS[k] for k in ("urdf", "identified", "identified+network")]
        lo, hi = ax.get_ylim()
        assert hi - lo < 4 * 5.0 and hi > res["urdf"][:, i].max()  # the lines, not the band
        assert f"observer alone {rms['urdf'][i]:.3g}" in ax.get_title(loc="left")
        assert ax.get_ylabel().endswith("[N·m]")
    pyplot().close(fig)
