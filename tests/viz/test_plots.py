"""Plot helpers: the start-up clip says what it hides, log ticks at the sizes, names."""

import numpy as np
import pytest

from phantom_ctrl.viz.plots import (
    CLIPPED_NOTE,
    clip_startup,
    display_name,
    equal_aspect_paths,
    log_ticks,
    pyplot,
)


@pytest.fixture
def ax():
    fig, ax = pyplot().subplots()
    yield ax
    pyplot().close(fig)


def _texts(ax):
    return [t.get_text() for t in ax.texts]


def test_clip_startup_ignores_the_spike_and_says_so(ax):
    t = np.linspace(0, 5, 501)
    err = 0.003 * np.sin(t)
    err[:5] = 0.04  # the observers' start-up transient
    ax.plot(t, err)
    lo, hi = clip_startup(ax, skip_s=0.2)
    assert hi < 0.01 and lo < -0.0025 and hi > 0.0025  # the scored part fills the range
    assert ax.get_ylim() == pytest.approx((lo, hi))
    assert CLIPPED_NOTE.format(skip=0.2) in _texts(ax)


def test_clip_startup_says_nothing_when_nothing_is_clipped(ax):
    t = np.linspace(0, 5, 501)
    ax.plot(t, np.sin(t))
    clip_startup(ax, skip_s=0.2)
    assert not _texts(ax)


def test_log_ticks_are_the_sizes_in_plain_numbers(ax):
    sizes = [1, 2, 4, 8, 16, 38]
    ax.plot(sizes, np.linspace(1, 0, len(sizes)))
    log_ticks(ax, sizes)
    ax.figure.canvas.draw()
    assert ax.get_xscale() == "log"
    assert list(ax.get_xticks()) == sizes
    assert [t.get_text() for t in ax.get_xticklabels()] == [str(s) for s in sizes]
    assert len(ax.xaxis.get_minorticklocs()) == 0


def test_equal_aspect_and_display_names(ax):
    equal_aspect_paths(ax)
    assert ax.get_aspect() == 1.0
    assert display_name("eso_position") == "ESO (position)"
    assert display_name("ndob") == "NDOB"
