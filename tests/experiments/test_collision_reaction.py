"""The reaction run: the figure-eight reaches the wall, and the reaction lowers the peak force."""

from __future__ import annotations

import numpy as np
import yaml

from phantom_ctrl.experiments.registry import parse_experiment
from phantom_ctrl.experiments.studies.collision_reaction import reaction_peaks
from phantom_ctrl.resources import config_dir


def test_wall_is_reached_and_reaction_cuts_the_peak():
    raw = yaml.safe_load((config_dir() / "collision_detection.yaml").read_text())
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
    raw = yaml.safe_load((config_dir() / "collision_detection_panda.yaml").read_text())
    raw["params"]["reaction_duration"] = 1.2
    _, base, params = parse_experiment(raw)
    thr = np.array([0.6, 1.2, 0.6, 3.2, 0.3, 0.5, 0.04])  # above the NDOB's free |tau_hat| [N·m]
    out = reaction_peaks(params, base, None, thr)
    assert out["first_contact_s"] is not None and out["first_contact_s"] > params.skip_s
    assert out["detection_time_s"] is not None
    assert out["detection_time_s"] >= out["first_contact_s"]
    # the clamping approach: without a reaction the arm keeps pressing after the impact; the
    # reaction (detected within the impact) ends the pressing and most of the force integral
    assert out["sustained_peak_without_reaction_N"] > 1.0
    assert out["sustained_peak_with_reaction_N"] < 0.5 * out["sustained_peak_without_reaction_N"]
    assert out["force_integral_with_reaction_Ns"] < 0.5 * out["force_integral_without_reaction_Ns"]
    assert out["time_in_contact_with_reaction_s"] < out["time_in_contact_without_reaction_s"]
    assert 0.0 < out["touch_speed_without_reaction_m_s"] <= 1.2 * params.approach_speed


def test_held_reference_rests_then_plays_from_its_start():
    from phantom_ctrl.experiments.studies.collision_reaction import Held
    from phantom_ctrl.trajectories.figure_eight import FigureEight

    eight = FigureEight(np.zeros(3), ramp_time=1.0)
    t = np.linspace(0.0, 3.0, 31)
    ref, held = eight.sample(t), Held(eight, 1.0).sample(t)
    assert np.allclose(held.pos[t < 1.0], ref.pos[0]) and not held.vel[t < 1.0].any()
    assert np.allclose(held.pos[t >= 1.0], eight.sample(t[t >= 1.0] - 1.0).pos)


def test_approach_is_a_trapezoid_into_the_wall_and_rests_at_its_end():
    from phantom_ctrl.experiments.studies.collision_reaction import Approach

    u = np.array([0.0, 1.0, 0.0])
    ap = Approach(np.zeros(3), 2 * u, distance=0.06, speed=0.25, accel=2.0, hold=0.5)
    t = np.arange(0.0, 1.5, 1e-4)
    ref = ap.sample(t)
    p, v = ref.pos[:, 0], ref.vel[:, 0]
    assert np.allclose(p[t < 0.5], 0.0) and not v[t < 0.5].any()
    assert np.allclose(p[-1], 0.06 * u) and not v[-1].any()
    assert np.allclose(p[:, [0, 2]], 0.0)  # along the direction only
    assert np.abs(v).max() <= 0.25 + 1e-12 and np.isclose(np.abs(v).max(), 0.25)
    assert np.allclose(np.gradient(p[:, 1], t), v[:, 1], atol=2e-3)  # consistent derivatives
    assert np.allclose(np.gradient(v[:, 1], t)[(t > 0.51) & (t < 0.6)], ref.acc[:, 0, 1][
        (t > 0.51) & (t < 0.6)], atol=1e-6)
    short = Approach(np.zeros(3), u, distance=0.01, speed=0.25, accel=2.0)  # a triangle
    assert np.isclose(np.abs(short.sample(t).vel).max(), np.sqrt(2.0 * 0.01), rtol=1e-3)
