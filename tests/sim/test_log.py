"""RunLog: read-only arrays, the docs/design.md §5 column names, Parquet round trip."""

from __future__ import annotations

import numpy as np
import pytest

from phantom_ctrl.errors import PhantomCtrlError
from phantom_ctrl.io.log import read_log
from phantom_ctrl.sim.run import simulate


@pytest.fixture(scope="module")
def log():
    # the NumPy engine: the layout is both engines' (the parity tests), and no loop is compiled
    return simulate({"sim": {"duration": 0.3, "engine": "numpy"}, "observers": ["ndob", "gmo"]})


def test_arrays_are_read_only(log):
    with pytest.raises(ValueError):
        log["q"][0, 0, 0] = 1.0
    with pytest.raises(ValueError):
        log.t[0] = 1.0
    with pytest.raises(ValueError):
        log.run(0)["tau_dist"][:] = 0.0


def test_columns_follow_design_section_5(log):
    cols = log.columns(0)
    expected = ["t"]
    for name, d in [("q", 3), ("v", 3), ("x", 3), ("xdot", 3), ("x_des", 3), ("tau_cmd", 3),
                    ("tau_ext", 3), ("tau_int", 3), ("tau_dist", 3), ("F_ext", 3),
                    ("F_contact", 3), ("tau_hat_ndob", 3), ("tau_hat_gmo", 3)]:
        expected += [f"{name}_{i}" for i in range(1, d + 1)]
    assert sorted(cols) == sorted(expected)
    assert all(len(c) == len(log.t) for c in cols.values())


def test_parquet_round_trip_keeps_signals_and_metadata(log, tmp_path):
    from phantom_ctrl import __version__

    back = read_log(log.to_parquet(tmp_path / "log.parquet"))
    assert back.signals.keys() == log.signals.keys()
    for name in log.signals:
        np.testing.assert_array_equal(back[name], log[name])
    np.testing.assert_array_equal(back.t, log.t)
    assert back.metadata["version"] == __version__
    assert back.metadata["config"]["sim"]["duration"] == 0.3
    assert not back["q"].flags.writeable


def test_missing_log_file_and_unknown_signal(tmp_path, log):
    with pytest.raises(PhantomCtrlError, match="not found"):
        read_log(tmp_path / "nope.parquet")
    with pytest.raises(KeyError, match="available"):
        log["tau_nope"]
