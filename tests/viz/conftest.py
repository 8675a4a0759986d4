"""Short simulated logs (0.5 s) shared by the viz tests."""

import numpy as np
import pytest

import phantom_ctrl

# The Phantom's figure eight rises above y = 5 mm early on: the half-space y > 5 mm is hit.
PHANTOM_CONFIG = {
    "sim": {"duration": 0.5},
    "trajectory": {"type": "figure_eight"},
    "disturbances": [
        {
            "type": "virtual_fixture",
            "shape": "halfspace",
            "point": [0, 0.005, 0],
            "normal": [0, -1, 0],
        }
    ],
}
UR5_CONFIG = {  # on the NumPy engine: the pictures do not depend on it, and no loop compiles
    "robot": {"name": "ur5"},
    "friction": {"enabled": False},
    "sim": {"duration": 0.5, "engine": "numpy"},
    "trajectory": {"type": "figure_eight"},
    "disturbances": [
        {
            "type": "virtual_fixture",
            "shape": "box",
            "lower": [0.3, -0.5, 0.0],
            "upper": [0.6, -0.3, 0.2],
        }
    ],
}


@pytest.fixture(scope="session")
def runs():
    """name → (log, robot, obstacle) for the Phantom and the UR5."""
    from phantom_ctrl.disturbances import Box, HalfSpace

    phantom_log = phantom_ctrl.simulate(PHANTOM_CONFIG)
    assert np.abs(phantom_log["F_contact"]).max() > 0.1, "the test log should have contact"
    ur5_log = phantom_ctrl.simulate(UR5_CONFIG)
    return {
        "phantom": (phantom_log, phantom_ctrl.load_phantom(), HalfSpace([0, 0.005, 0], [0, -1, 0])),
        "ur5": (ur5_log, phantom_ctrl.load_robot("ur5"), Box([0.3, -0.5, 0.0], [0.6, -0.3, 0.2])),
    }


@pytest.fixture(scope="session")
def phantom_parquet(runs, tmp_path_factory):
    """The Phantom log as a Parquet file (with its config in the metadata)."""
    path = tmp_path_factory.mktemp("logs") / "phantom.parquet"
    return runs["phantom"][0].to_parquet(path)
