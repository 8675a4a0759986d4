import numpy as np
import pytest

from phantom_ctrl.disturbances import Disturbance, JointTorque
from phantom_ctrl.errors import ShapeError


def test_constant_torque_broadcasts_and_is_read_only(make_terms):
    jt = JointTorque([0.1, -0.2, 0.3], external=False)
    q = np.zeros((4, 3))
    eff = jt.apply(0.0, q, q, make_terms(B=4))
    assert isinstance(jt, Disturbance) and not jt.external
    assert eff.force_task is None and not eff.contact
    np.testing.assert_array_equal(eff.tau, np.tile([0.1, -0.2, 0.3], (4, 1)))
    with pytest.raises(ValueError):
        eff.tau[0, 0] = 1.0


def test_callable_sees_the_state(make_terms):
    jt = JointTorque(lambda t, q, v, terms: -0.5 * v + t)
    q = np.zeros((2, 3))
    v = np.arange(6.0).reshape(2, 3)
    eff = jt.apply(2.0, q, v, make_terms(B=2))
    np.testing.assert_allclose(eff.tau, -0.5 * v + 2.0)
    assert jt.external


def test_bad_shapes_raise(make_terms):
    with pytest.raises(ShapeError):
        JointTorque(np.zeros((1, 2, 3)))
    with pytest.raises(ShapeError):
        JointTorque([np.nan, 0.0, 0.0])
    q = np.zeros((2, 3))
    with pytest.raises(ShapeError):
        JointTorque([1.0, 2.0]).apply(0.0, q, q, make_terms(B=2))
    with pytest.raises(ShapeError):
        JointTorque(lambda t, q, v, terms: np.zeros(4)).apply(0.0, q, q, make_terms(B=2))
