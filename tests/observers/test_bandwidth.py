"""Observer gains from one bandwidth: each observer's estimate has that −3 dB frequency."""

from __future__ import annotations

import numpy as np
import pytest

from phantom_ctrl.errors import ConfigError
from phantom_ctrl.observers.bandwidth import DEFAULT_BANDWIDTH, bandwidth_params, observer_params
from phantom_ctrl.observers.smo import minus_3db_bandwidth

W = 60.0  # [rad/s]


def test_table_i_is_the_default_bandwidth_on_the_phantom_to_the_bit():
    Y = observer_params("ndob", {}, 3, 1e-3 * np.eye(3))["Y"]
    assert np.array_equal(Y, np.diag([0.0958] * 3))
    assert DEFAULT_BANDWIDTH == 95.8
    assert observer_params("gmo", {}, 3, np.eye(3)) == {}  # its own default is a bandwidth


def test_the_ndob_bandwidth_is_its_pole_at_the_start_posture():
    rng = np.random.default_rng(0)
    A = rng.normal(size=(4, 4))
    M0 = A @ A.T + 4 * np.eye(4)
    Y = bandwidth_params("ndob", W, M0)["Y"]
    np.testing.assert_allclose(Y @ np.linalg.inv(M0), W * np.eye(4), atol=1e-12)  # L = ω_b I
    own = observer_params("ndob", {"M_hat": 2e-3}, 4, M0)["Y"]  # its own M̂ wins
    np.testing.assert_allclose(own, DEFAULT_BANDWIDTH * 2e-3 * np.eye(4))


def _gain_at(name: str, w: np.ndarray, p: dict) -> np.ndarray:
    """|H(jw)| of the observer's continuous estimate τ̂/τ_dist (docs/algorithms.md)."""
    s = 1j * w
    if name == "gmo":
        return np.abs(p["K_O"] / (s + p["K_O"]))
    if name in ("eso", "eso_position"):
        order = 2 if name == "eso" else 3
        return np.abs((p["omega"] / (s + p["omega"])) ** order)
    if name == "dkf":
        return np.abs(p["omega"] ** 2 / (s**2 + np.sqrt(2) * p["omega"] * s + p["omega"] ** 2))
    raise AssertionError(name)


@pytest.mark.parametrize("name", ["gmo", "eso", "eso_position", "dkf"])
def test_each_observer_falls_3_db_at_the_bandwidth(name):
    p = bandwidth_params(name, W, np.eye(2))
    assert _gain_at(name, np.array([W]), p)[0] == pytest.approx(1 / np.sqrt(2), rel=1e-9)


def test_the_smo_linear_part_falls_3_db_at_the_bandwidth():
    p = bandwidth_params("smo", W, np.eye(2))
    assert minus_3db_bandwidth(p["K1"], p["K2"]) == pytest.approx(W, rel=1e-12)


def test_bandwidth_next_to_its_gains_or_on_an_unknown_observer_is_refused():
    with pytest.raises(ConfigError, match="either bandwidth or Y"):
        observer_params("ndob", {"bandwidth": W, "Y": 1.0}, 3, np.eye(3))
    with pytest.raises(ConfigError, match="no bandwidth form"):
        observer_params("mine", {"bandwidth": W}, 3, np.eye(3))
    with pytest.raises(ConfigError, match="> 0"):
        observer_params("gmo", {"bandwidth": -1.0}, 3, np.eye(3))
    with pytest.raises(ConfigError, match="needs the robot"):
        observer_params("gmo", {"bandwidth": W}, 3, None)
