import numpy as np
import pytest

from phantom_ctrl.disturbances import HumanForce
from phantom_ctrl.errors import ConfigError, ShapeError

DIRECTION = np.array([0.0, 0.0, -2.0])
UNIT = np.array([0.0, 0.0, -1.0])


def profile():
    return HumanForce.ramp_hold_release(
        DIRECTION, 3.0, t_start=1.0, t_ramp=0.5, t_hold=2.0, t_release=1.0
    )


def test_key_times():
    hf = profile()
    t = np.array([0.0, 1.0, 1.25, 1.5, 2.5, 3.5, 4.0, 4.5, 10.0])
    mags = np.array([0.0, 0.0, 1.5, 3.0, 3.0, 3.0, 1.5, 0.0, 0.0])
    np.testing.assert_allclose(hf.force(t), mags[:, None] * UNIT, atol=1e-15)


def test_scalar_and_vector_evaluation_agree(make_terms):
    hf = profile()
    terms = make_terms(B=2)
    for t in np.linspace(-1.0, 6.0, 141):
        eff = hf.apply(t, np.zeros((2, 3)), np.zeros((2, 3)), terms)
        np.testing.assert_allclose(eff.force_task, np.tile(hf.force(t)[0], (2, 1)), atol=1e-15)


def test_continuity():
    hf = profile()
    t = np.linspace(0.0, 6.0, 600001)
    F = hf.force(t)
    assert np.max(np.abs(np.diff(F, axis=0))) <= 3.0 / 0.5 * (t[1] - t[0]) + 1e-12


def test_zero_hold_is_a_triangle():
    hf = HumanForce.ramp_hold_release(UNIT, 2.0, 0.0, 1.0, 0.0, 1.0)
    np.testing.assert_allclose(hf.force(np.array([0.5, 1.0, 1.5]))[:, 2], [-1.0, -2.0, -1.0])


def test_zero_ramp_and_release_are_steps():
    hf = HumanForce.ramp_hold_release(UNIT, 2.0, 1.0, 0.0, 1.0, 0.0)
    t = np.array([0.999, 1.0, 1.5, 2.0, 2.001])
    np.testing.assert_allclose(hf.force(t)[:, 2], [0.0, -2.0, -2.0, -2.0, 0.0])


def test_per_run_profiles(make_terms):
    forces = np.zeros((3, 2, 3))
    forces[1, 0] = [1.0, 0.0, 0.0]
    forces[1, 1] = [0.0, 2.0, 0.0]
    hf = HumanForce([0.0, 1.0, 2.0], forces)
    assert hf.per_run
    terms = make_terms(B=2)
    eff = hf.apply(0.5, np.zeros((2, 3)), np.zeros((2, 3)), terms)
    np.testing.assert_allclose(eff.force_task, [[0.5, 0.0, 0.0], [0.0, 1.0, 0.0]])
    assert hf.force(np.array([0.5, 3.0])).shape == (2, 2, 3)
    with pytest.raises(ShapeError):
        hf.apply(0.5, np.zeros((3, 3)), np.zeros((3, 3)), make_terms(B=3))


@pytest.mark.parametrize(
    "make, error",
    [
        (lambda: HumanForce([0.0, 1.0], np.zeros((3, 3))), ShapeError),
        (lambda: HumanForce([0.0], np.zeros((1, 3))), ShapeError),
        (lambda: HumanForce([0.0, 1.0], np.zeros((2, 2))), ShapeError),
        (lambda: HumanForce([1.0, 1.0], np.zeros((2, 3))), ConfigError),
        (lambda: HumanForce.ramp_hold_release(UNIT, 1.0, 0.0, -0.1, 1.0, 1.0), ConfigError),
        (lambda: HumanForce.ramp_hold_release(UNIT, 1.0, 0.0, 0.0, 0.0, 0.0), ConfigError),
        (lambda: HumanForce.ramp_hold_release(UNIT, 1.0, 0.0, 1.0, -1.0, 1.0), ConfigError),
        (lambda: HumanForce.ramp_hold_release(np.zeros(3), 1.0, 0.0, 1.0, 1.0, 1.0), ConfigError),
    ],
)
def test_bad_arguments_raise(make, error):
    with pytest.raises(error):
        make()
