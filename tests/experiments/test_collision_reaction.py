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
    assert out["peak_contact_force_with_reaction_N"] < out["peak_contact_force_without_reaction_N"]
