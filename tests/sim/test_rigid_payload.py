"""A rigid point-mass payload in the true plant: its effect is external ground truth."""

import numpy as np
import pytest

from phantom_ctrl.sim.run import simulate


def _cfg(rigid: bool) -> dict:
    return {
        "sim": {"duration": 1.0, "log_every": 1},
        "estimate": {"model_error": 0.0},
        "friction": {"enabled": False},
        "trajectory": {"type": "setpoint"},
        "disturbances": [{"type": "payload", "mass": 0.022, "rigid": rigid}],
    }


@pytest.fixture(scope="module")
def logs():
    return simulate(_cfg(True)), simulate(_cfg(False))


def test_rigid_payload_at_rest_equals_its_weight(logs):
    rigid, weight = logs
    # held still by NDOB compensation, the rigid mass acts through gravity only
    np.testing.assert_allclose(rigid["tau_ext"][-1], weight["tau_ext"][-1], atol=1e-6)
    m_g = 0.022 * 9.81
    np.testing.assert_allclose(rigid["F_ext"][-1, 0], [0.0, -m_g, 0.0], atol=1e-5)


def test_rigid_payload_ground_truth_is_consistent(logs):
    rigid, _ = logs
    np.testing.assert_allclose(rigid["tau_dist"], rigid["tau_ext"] + rigid["tau_int"],
                               atol=1e-15)
    # the estimate model does not know the payload: the NDOB sees it as disturbance
    np.testing.assert_allclose(rigid["tau_hat_ndob"][-1], rigid["tau_dist"][-1], atol=1e-6)


def test_rigid_payload_inertia_shows_in_transients(logs):
    rigid, weight = logs
    # while the arm moves, the point mass adds m·Jᵀ a on top of its weight
    diff = np.abs(rigid["tau_ext"] - weight["tau_ext"]).max()
    assert diff > 1e-7
