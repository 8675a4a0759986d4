"""Virtual-fixture contact: the peak force is converged at the default substep count."""

from __future__ import annotations

import numpy as np

from phantom_ctrl.sim.config import SimCfg


def peak_contact_force(log) -> float:
    return float(np.linalg.norm(log["F_contact"], axis=2).max())


def test_halving_the_default_substep_changes_the_peak_contact_force_by_under_one_percent(
    simh, capsys
):
    s = SimCfg().substeps  # the documented default, used for contact runs too
    peaks = [
        peak_contact_force(simh.run(simh.figure_eight, "sim.duration=5", simh.fixture,
                                    f"sim.substeps={k}"))
        for k in (s, 2 * s)
    ]
    change = abs(peaks[1] - peaks[0]) / peaks[1]
    with capsys.disabled():
        print(f"\npeak contact force {peaks[0]:.4f} N (substeps {s}), {peaks[1]:.4f} N "
              f"(substeps {2 * s}): change {change:.3%}")
    assert peaks[0] > 1.0  # NDOB compensation cancels the contact force: deep penetration
    assert change < 0.01


def test_contact_force_pushes_out_of_the_obstacle_only_inside_it(simh):
    log = simh.run(simh.figure_eight, "sim.duration=5", simh.fixture)
    y, Fy = log["x"][:, 0, 1], log["F_contact"][:, 0, 1]
    inside = y > 0.01
    assert inside.any() and (~inside).any()
    assert np.all(Fy[~inside] == 0.0)
    assert np.all(Fy[inside] <= 0.0) and Fy[inside].min() < 0.0  # exit normal is −y
    np.testing.assert_array_equal(log["F_contact"][..., [0, 2]], 0.0)
