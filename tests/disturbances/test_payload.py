import numpy as np
import pytest

from phantom_ctrl.disturbances import Disturbance, PayloadWeight
from phantom_ctrl.errors import ConfigError, GainError, ShapeError


def test_torque_is_jacobian_transpose_of_weight(make_terms):
    terms = make_terms(B=3)
    pw = PayloadWeight()
    eff = pw.apply(0.0, np.zeros((3, 3)), np.zeros((3, 3)), terms)
    F = np.array([0.0, -0.022 * 9.81, 0.0])
    np.testing.assert_allclose(eff.tau, np.einsum("bjn,j->bn", terms.J, F), rtol=1e-14)
    np.testing.assert_allclose(eff.force_task, np.tile(F, (3, 1)))
    assert isinstance(pw, Disturbance) and pw.external and not eff.contact


def test_column_orthogonal_to_up_gives_zero(make_terms):
    terms = make_terms(B=2)
    terms.J[:, 1, 0] = 0.0  # joint 1 (base yaw) moves the end effector only horizontally
    eff = PayloadWeight().apply(0.0, np.zeros((2, 3)), np.zeros((2, 3)), terms)
    np.testing.assert_allclose(eff.tau[:, 0], 0.0, atol=1e-15)
    assert np.all(np.abs(eff.tau[:, 1:]) > 0)


def test_up_axis_is_normalised_and_force_read_only():
    pw = PayloadWeight(mass=0.1, gravity=10.0, up_axis=(0.0, 0.0, 2.0))
    np.testing.assert_allclose(pw.force, [0.0, 0.0, -1.0])
    with pytest.raises(ValueError):
        pw.force[0] = 1.0


def test_batch_size_change_is_followed(make_terms):
    pw = PayloadWeight()
    for B in (1, 5, 2):
        eff = pw.apply(0.0, np.zeros((B, 3)), np.zeros((B, 3)), make_terms(B=B))
        assert eff.tau.shape == (B, 3) and eff.force_task.shape == (B, 3)


def test_start_time_switches_the_weight_on(make_terms):
    pw = PayloadWeight(start_time=1.0)
    terms = make_terms(B=2)
    q = np.zeros((2, 3))
    before, after = pw.apply(0.999, q, q, terms), pw.apply(1.0, q, q, terms)
    np.testing.assert_array_equal(before.tau, 0.0)
    np.testing.assert_array_equal(before.force_task, 0.0)
    np.testing.assert_allclose(after.tau, pw.force @ terms.J)


@pytest.mark.parametrize(
    "kwargs, error",
    [
        (dict(mass=-0.01), GainError),
        (dict(gravity=0.0), GainError),
        (dict(up_axis=(0.0, 0.0, 0.0)), ConfigError),
        (dict(up_axis=(0.0, 1.0)), ShapeError),
        (dict(start_time=np.nan), ConfigError),
    ],
)
def test_bad_arguments_raise(kwargs, error):
    with pytest.raises(error):
        PayloadWeight(**kwargs)
