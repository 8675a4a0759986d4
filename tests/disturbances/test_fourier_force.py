import numpy as np
import pytest

from phantom_ctrl.disturbances import FourierForce
from phantom_ctrl.errors import ConfigError, ShapeError


def eq8(t):
    """Eq. (8) of the paper, written out term by term with its parameters."""
    t1, a1, a2, a3, n1, n2, n3, p2, p3 = 10.0, 0.1, 0.15, 0.05, 1, 2, 3, np.pi / 2, np.pi
    w = 2 * np.pi / t1
    fx = a1 * np.sin(w * n1 * t) + a2 * np.sin(w * n2 * t - p2) + a3 * np.sin(w * n3 * t - p3)
    fy = a1 * np.cos(w * n1 * t) + a2 * np.cos(w * n2 * t - p2) + a3 * np.cos(w * n3 * t - p3)
    fz = a1 * np.cos(w * n1 * t) + a2 * np.sin(w * n2 * t - p2) + a3 * np.cos(w * n3 * t - p3)
    return np.stack([fx, fy, fz], axis=-1)


def test_matches_eq8_at_sample_times(make_terms):
    ff = FourierForce()
    t = np.linspace(0.0, 25.0, 251)
    np.testing.assert_allclose(ff.force(t), eq8(t), atol=1e-15)
    terms = make_terms(B=2)
    for tk in (0.0, 1.3, 7.7):
        eff = ff.apply(tk, np.zeros((2, 3)), np.zeros((2, 3)), terms)
        np.testing.assert_allclose(eff.force_task, np.tile(eq8(tk), (2, 1)), atol=1e-15)


def test_periodic_with_t1():
    ff = FourierForce()
    t = np.linspace(0.0, 10.0, 101)
    np.testing.assert_allclose(ff.force(t + 10.0), ff.force(t), atol=1e-14)
    assert not np.allclose(ff.force(t + 5.0), ff.force(t))  # t1 is the fundamental period


def test_components_follow_the_eq8_pattern():
    F = FourierForce().force(np.linspace(0.0, 10.0, 1001))
    assert not np.allclose(F[:, 0], F[:, 1])
    assert not np.allclose(F[:, 1], F[:, 2]) and not np.allclose(F[:, 0], F[:, 2])
    # orthogonal harmonics: each component's mean square over t1 is (a1² + a2² + a3²) / 2
    power = 0.5 * (0.1**2 + 0.15**2 + 0.05**2)
    np.testing.assert_allclose(np.mean(F[:-1] ** 2, axis=0), power, rtol=1e-9)
    # F_z shares the cos terms 1, 3 with F_y and the sin term 2 with F_x
    fy_minus_fz = F[:, 1] - F[:, 2]
    fx_minus_fz = F[:, 0] - F[:, 2]
    t = np.linspace(0.0, 10.0, 1001)
    th2 = 2 * np.pi * 2 * t / 10 - np.pi / 2
    np.testing.assert_allclose(fy_minus_fz, 0.15 * (np.cos(th2) - np.sin(th2)), atol=1e-15)
    assert np.max(np.abs(fx_minus_fz)) > 0.1


def test_scale_and_start_time():
    base, late = FourierForce(), FourierForce(scale=2.0, start_time=3.0)
    np.testing.assert_array_equal(late.force(np.array([0.0, 2.999])), 0.0)
    t = np.linspace(3.0, 13.0, 51)
    np.testing.assert_allclose(late.force(t), 2.0 * base.force(t - 3.0), atol=1e-15)


@pytest.mark.parametrize(
    "kwargs, error",
    [
        (dict(period=0.0), ConfigError),
        (dict(period=np.inf), ConfigError),
        (dict(amplitudes=(0.1, 0.2)), ShapeError),
        (dict(phases=(0.0, np.nan, 0.0)), ShapeError),
        (dict(scale=np.nan), ConfigError),
    ],
)
def test_bad_arguments_raise(kwargs, error):
    with pytest.raises(error):
        FourierForce(**kwargs)
