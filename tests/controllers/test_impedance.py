"""Impedance control, Eq. (3): with the true model it cancels the dynamics."""

from __future__ import annotations

import numpy as np
import pytest

from phantom_ctrl.controllers.base import TaskReference
from phantom_ctrl.controllers.impedance import ImpedanceController
from phantom_ctrl.errors import GainError
from phantom_ctrl.model.terms import State
from phantom_ctrl.sim.metrics import tracking_rms_mm
from phantom_ctrl.sim.run import simulate


@pytest.fixture(scope="module")
def phantom():
    from phantom_ctrl.model.loading import load_phantom

    return load_phantom()


def random_states(rng, B=8):
    q = rng.uniform([-0.5, -0.3, 0.2], [0.5, 0.5, 0.9], (B, 3))
    return q, rng.uniform(-1.0, 1.0, (B, 3))


def test_eq3_on_the_true_model_gives_the_impedance_closed_loop(phantom):
    """ẍ = ẍ_d + M_x⁻¹ F with F = D ė + K e and M_x⁻¹ = J M⁻¹ Jᵀ (Eq. (2) with M_m = M_x)."""
    rng = np.random.default_rng(0)
    q, v = random_states(rng)
    terms = phantom.terms(q, v)
    ref = TaskReference(terms.x + rng.normal(0, 0.01, (8, 3)),
                        terms.xdot + rng.normal(0, 0.1, (8, 3)), rng.normal(0, 1.0, (8, 3)))
    ctrl = ImpedanceController(stiffness=[7.5, 20.0, 3.0], damping=2.0)
    tau = ctrl.compute(State(0.0, q, v), ref, terms)
    qdd = phantom.forward_dynamics(q, v, tau)
    xdd = np.einsum("bij,bj->bi", terms.J, qdd) + terms.Jdot_v
    F = (ref.x - terms.x) @ ctrl.K.T + (ref.xdot - terms.xdot) @ ctrl.D.T
    Mx_inv = terms.J @ np.linalg.solve(terms.M, terms.J.transpose(0, 2, 1))
    np.testing.assert_allclose(xdd - ref.xddot, np.einsum("bij,bj->bi", Mx_inv, F),
                               rtol=1e-8, atol=1e-8)


def test_true_model_without_disturbance_tracks_the_figure_eight_almost_exactly():
    exact = {
        "sim": {"duration": 2.0},
        "estimate": {"model_error": 0.0, "mass_matrix": None},
        "friction": {"enabled": False},
        "compensation": {"source": "none"},
    }
    rms = tracking_rms_mm(simulate(exact))[0]
    rms_half_dt = tracking_rms_mm(simulate({**exact, "sim": {"duration": 2.0, "dt": 5e-4}}))[0]
    rms_error = tracking_rms_mm(simulate({**exact, "estimate": {"model_error": 0.1,
                                                                 "mass_matrix": None}}))[0]
    assert rms < 0.02  # [mm], against a 20 mm figure-eight
    assert rms < 0.02 * rms_error
    # what remains is the zero-order hold of the 1 kHz loop: first order in dt
    assert 1.8 < rms / rms_half_dt < 2.2


@pytest.mark.parametrize(
    "kwargs",
    [
        {"stiffness": -1.0},
        {"stiffness": [1.0, 2.0]},
        {"stiffness": np.nan},
        {"stiffness": [[1.0, 2.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]},
        {"damping": -0.5},
    ],
)
def test_bad_gains_raise(kwargs):
    with pytest.raises(GainError):
        ImpedanceController(**kwargs)


def test_default_damping_is_critical_for_unit_task_mass():
    ctrl = ImpedanceController(7.5)
    np.testing.assert_allclose(ctrl.D, 2.0 * np.sqrt(7.5) * np.eye(3))
    with pytest.raises(ValueError):
        ctrl.K[0, 0] = 1.0  # gains are read-only
