"""Closed-loop tracking: impedance (Eq. 3) + NDOB (Eq. 7) against 10 % model error."""

from __future__ import annotations

import pytest

from phantom_ctrl.sim.metrics import tracking_rms_mm


@pytest.mark.parametrize("name", ["figure_eight", "exciting"])
def test_ndob_compensation_tracks_and_none_does_not(simh, name, capsys):
    path = getattr(simh, name)
    with_ndob = tracking_rms_mm(simh.run(path, "sim.duration=5"))[0]
    without = tracking_rms_mm(simh.run(path, "sim.duration=5", "compensation.source=none"))[0]
    with capsys.disabled():
        print(f"\n{name}: RMS task error {with_ndob:.4f} mm with NDOB, {without:.4f} mm without")
    assert with_ndob < 0.5
    assert without > 10 * with_ndob
