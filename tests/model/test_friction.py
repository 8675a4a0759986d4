"""StribeckFriction: Eq. (5) limits, symmetry, smoothing and validation."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from phantom_ctrl.errors import GainError, ShapeError
from phantom_ctrl.model import StribeckFriction

PHANTOM = StribeckFriction.phantom()


def test_table_one_defaults():
    np.testing.assert_array_equal(PHANTOM.Fc, [0.0049, 0.0031, 0.001])
    np.testing.assert_array_equal(PHANTOM.Fs, [0.0035, 0.0028, 0.00165])
    np.testing.assert_array_equal(PHANTOM.Fv, [0.06, 0.048, 0.032])
    np.testing.assert_array_equal(PHANTOM.vs, [0.00038, 0.0003, 0.00024])
    assert PHANTOM.sigma == 2.0 and PHANTOM.smooth_velocity is None and PHANTOM.nv == 3


@settings(deadline=None)  # no timing in tests: the first call may load the compiled cache
@given(st.lists(st.floats(-50, 50), min_size=3, max_size=3))
def test_odd_function(v):
    v = np.array(v)
    for model in (PHANTOM, StribeckFriction.phantom(smooth_velocity=1e-3)):
        np.testing.assert_allclose(model.torque(-v), -model.torque(v), atol=0)


def test_limits_at_zero_velocity_are_static_friction():
    tiny = np.full(3, 1e-12)
    np.testing.assert_allclose(PHANTOM.torque(tiny)[0], PHANTOM.Fs, rtol=1e-6)
    np.testing.assert_allclose(PHANTOM.torque(-tiny)[0], -PHANTOM.Fs, rtol=1e-6)
    np.testing.assert_array_equal(PHANTOM.torque(np.zeros(3)), 0.0)


def test_large_velocity_asymptote_is_coulomb_plus_viscous():
    for v in (0.05, 1.0, -3.0):
        V = np.full((1, 3), v)
        expected = PHANTOM.Fc * np.sign(v) + PHANTOM.Fv * v
        np.testing.assert_allclose(PHANTOM.torque(V), expected[None], rtol=1e-12)


def test_smooth_variant_is_continuous_and_converges_to_sign():
    smooth = StribeckFriction.phantom(smooth_velocity=1e-4)
    eps = np.full(3, 1e-12)
    assert np.abs(smooth.torque(eps) - smooth.torque(-eps)).max() < 1e-9

    def max_jump(model: StribeckFriction, points: int) -> float:
        grid = np.linspace(-0.01, 0.01, points)[:, None].repeat(3, axis=1)
        return float(np.abs(np.diff(model.torque(grid), axis=0)).max())

    # continuous: halving the grid step halves the largest jump (Lipschitz)
    ratio = max_jump(smooth, 10001) / max_jump(smooth, 20001)
    assert 1.9 < ratio < 2.1
    # the sign version jumps by about 2 Fs across v = 0 however fine the grid
    assert max_jump(PHANTOM, 20000) > 1.9 * PHANTOM.Fs.min()
    far = np.full((1, 3), 0.5)
    np.testing.assert_allclose(smooth.torque(far), PHANTOM.torque(far), rtol=1e-12)


def test_batched_shape():
    V = np.random.default_rng(0).normal(size=(7, 3))
    out = PHANTOM.torque(V)
    assert out.shape == (7, 3)
    np.testing.assert_allclose(out[2], PHANTOM.torque(V[2])[0])


@pytest.mark.parametrize(
    "kwargs",
    [
        {"Fc": [-0.1, 0, 0]},
        {"Fs": [0.1, 0.1]},
        {"Fv": [np.nan, 0, 0]},
        {"vs": [0.0, 1.0, 1.0]},
        {"sigma": 0.0},
        {"smooth_velocity": -1.0},
    ],
)
def test_invalid_parameters_raise_gain_error(kwargs):
    params = {"Fc": [0.1] * 3, "Fs": [0.1] * 3, "Fv": [0.1] * 3, "vs": [0.1] * 3}
    params.update(kwargs)
    with pytest.raises(GainError):
        StribeckFriction(**params)


def test_bad_velocity_shape_raises():
    with pytest.raises(ShapeError, match="v must have shape"):
        PHANTOM.torque(np.zeros(4))
    with pytest.raises(ShapeError, match="NaN"):
        PHANTOM.torque([0.0, np.nan, 0.0])


def test_asymmetric_levels_and_offset_act_per_direction():
    Fc, Fc_neg, Fv, off = [0.3, 0.5], [0.4, 0.2], [0.1, 0.2], [0.05, -0.1]
    f = StribeckFriction(Fc=Fc, Fs=[0.35, 0.6], Fv=Fv, vs=[0.01, 0.01], smooth_velocity=1e-3,
                         Fc_negative=Fc_neg, Fs_negative=[0.5, 0.25], offset=off)
    for v in (0.5, -0.5):  # far past the Stribeck velocity: levels, viscous and offset only
        level = np.array(Fc) if v > 0 else -np.array(Fc_neg)
        np.testing.assert_allclose(f.torque(np.full(2, v))[0], level + np.multiply(Fv, v) + off,
                                   rtol=1e-12)
    np.testing.assert_allclose(f.torque(np.zeros(2))[0], off)  # at rest: the offset alone
    assert not f.symmetric and PHANTOM.symmetric
    with pytest.raises(GainError, match="Fc_negative"):
        StribeckFriction(Fc=Fc, Fs=Fc, Fv=Fv, vs=[1, 1], Fc_negative=[-0.1, 0.1])


@pytest.mark.parametrize("smooth", [None, 1e-3])
def test_explicit_symmetric_levels_give_eq_5_to_the_bit(smooth):
    p = {"Fc": PHANTOM.Fc, "Fs": PHANTOM.Fs, "Fv": PHANTOM.Fv, "vs": PHANTOM.vs,
         "smooth_velocity": smooth}
    V = np.random.default_rng(1).normal(scale=1e-3, size=(200, 3))
    V[:3] = 0.0
    same = StribeckFriction(**p, Fc_negative=PHANTOM.Fc, Fs_negative=PHANTOM.Fs, offset=[0.0] * 3)
    assert same.torque(V).tobytes() == StribeckFriction(**p).torque(V).tobytes()
