"""A new robot on the first try: the config a new user writes first runs on an arm it names.

Two arms here (the Kinova with its end-effector link, whose middle-of-range posture is
singular, and the Unitree Z1, whose shoulder range starts at 0); every arm ``load_robot``
knows by name is in ``benchmarks/bench_new_robots.py``.
"""

from __future__ import annotations

import numpy as np
import pytest

from phantom_ctrl.sim.build import build
from phantom_ctrl.sim.config import parse_config


def minimal_config(name: str, ee_frame: str | None = None) -> dict:
    robot = {"name": name} if ee_frame is None else {"name": name, "ee_frame": ee_frame}
    return {"robot": robot, "sim": {"duration": 2.0}, "estimate": {"model_error": 0.1},
            "friction": {"enabled": False}, "controller": {"type": "impedance"},
            "observers": ["ndob"], "trajectory": {"type": "figure_eight"}}


@pytest.mark.parametrize("name, ee_frame", [("kinova", "j2s6s200_end_effector"), ("z1", None)])
def test_the_minimal_config_tracks_and_estimates_on_a_new_arm(name, ee_frame):
    built = build(parse_config(minimal_config(name, ee_frame)))
    assert built.warnings == []
    derived = built.simulation.metadata["derived"]
    assert {"controller.stiffness", "controller.null_space.damping", "observers.ndob"} <= set(
        derived)
    log = built.simulation.run(built.q0, built.v0)
    assert log.metadata["engine"] == "compiled"
    late = log.t >= 1.0
    err = np.linalg.norm((log["x"] - log["x_des"])[late], axis=-1)
    assert 1e3 * np.sqrt(np.mean(err**2)) <= 1.0  # [mm]
    dist, miss = log["tau_dist"][late], log["tau_hat_ndob"][late] - log["tau_dist"][late]
    assert np.sqrt(np.mean(miss**2)) <= 0.1 * np.sqrt(np.mean(dist**2))
