"""The reaction run: the figure-eight reaches the wall, and the reaction lowers the peak force."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from phantom_ctrl.experiments import collision_detection as cd
from phantom_ctrl.experiments.collision_reaction import reaction_peaks
from phantom_ctrl.experiments.registry import parse_experiment


def test_wall_is_reached_and_reaction_cuts_the_peak():
    raw = yaml.safe_load((Path(cd.__file__).parents[2] / "configs" /
                          "collision_detection.yaml").read_text())
    raw["params"]["reaction_duration"] = 1.5
    _, base, params = parse_experiment(raw)
    # the wall is 10 mm above the start; Eq. (9) with R = 20 mm rises past it
    out = reaction_peaks(params, base, None, np.full(3, 0.05))
    assert out["peak_contact_force_without_reaction_N"] > 0.1
    assert out["detection_time_s"] is not None
    # the wall is touched only after the detector is armed, and the alarm follows the touch
    assert params.skip_s < out["first_contact_s"] <= out["detection_time_s"]
    assert out["peak_contact_force_with_reaction_N"] < out["peak_contact_force_without_reaction_N"]


def test_panda_reaction_is_not_triggered_by_the_start_up_transient():
    """The Panda's start (1.5 s arming) raises no alarm: the first alarm follows the touch."""
    raw = yaml.safe_load((Path(cd.__file__).parents[2] / "configs" /
                          "collision_detection_panda.yaml").read_text())
    raw["params"]["reaction_duration"] = 1.2
    _, base, params = parse_experiment(raw)
    thr = np.array([0.6, 1.2, 0.6, 3.2, 0.3, 0.5, 0.04])  # above the NDOB's free |tau_hat| [N·m]
    out = reaction_peaks(params, base, None, thr)
    assert out["first_contact_s"] is not None and out["first_contact_s"] > params.skip_s
    assert out["detection_time_s"] is not None
    assert out["detection_time_s"] >= out["first_contact_s"]


def test_held_reference_rests_then_plays_from_its_start():
    from phantom_ctrl.experiments.collision_reaction import Held
    from phantom_ctrl.trajectories.figure_eight import FigureEight

    eight = FigureEight(np.zeros(3), ramp_time=1.0)
    t = np.linspace(0.0, 3.0, 31)
    ref, held = eight.sample(t), Held(eight, 1.0).sample(t)
    assert np.allclose(held.pos[t < 1.0], ref.pos[0]) and not held.vel[t < 1.0].any()
    assert np.allclose(held.pos[t >= 1.0], eight.sample(t[t >= 1.0] - 1.0).pos)
