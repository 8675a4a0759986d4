import numpy as np
import pytest

from phantom_ctrl.errors import ConfigError, ShapeError
from phantom_ctrl.trajectories import FigureEight, Trajectory, quintic_blend

CENTER = np.array([0.01, -0.02, 0.03])


def test_shape_matches_eq9():
    fe = FigureEight(CENTER, R=0.02, period=5.0, n_runs=3)
    t = np.linspace(0.0, 10.0, 97)
    ref = fe.sample(t)
    assert isinstance(fe, Trajectory) and ref.space == "task"
    assert ref.pos.shape == (97, 3, 3)
    w = 2 * np.pi / 5.0
    rel = ref.pos - CENTER
    x_d = 0.02 * np.sin(w * t) * np.cos(w * t)
    y_d = 0.02 * np.sin(w * t) + 0.02
    np.testing.assert_allclose(rel[..., 0], np.tile(x_d[:, None], (1, 3)), atol=1e-15)
    np.testing.assert_allclose(rel[..., 1], np.tile(y_d[:, None], (1, 3)), atol=1e-15)
    np.testing.assert_array_equal(rel[..., 2], 0.0)


def test_periodic_with_t1():
    fe = FigureEight(CENTER, period=5.0)
    t = np.linspace(0.0, 5.0, 51)
    a, b = fe.sample(t), fe.sample(t + 5.0)
    for x, y in ((a.pos, b.pos), (a.vel, b.vel), (a.acc, b.acc)):
        np.testing.assert_allclose(x, y, atol=1e-14)


@pytest.mark.parametrize("ramp_time", [0.0, 1.5])
def test_derivatives_by_finite_differences(ramp_time):
    fe = FigureEight(CENTER, R=0.03, period=4.0, ramp_time=ramp_time)
    t = np.linspace(0.01, 8.0, 300)
    h = 1e-6
    r, rp, rm = fe.sample(t), fe.sample(t + h), fe.sample(t - h)
    np.testing.assert_allclose((rp.pos - rm.pos) / (2 * h), r.vel, atol=1e-8)
    np.testing.assert_allclose((rp.vel - rm.vel) / (2 * h), r.acc, atol=1e-7)


def test_path_bounds():
    R = 0.02
    fe = FigureEight(CENTER, R=R)
    rel = fe.sample(np.linspace(0.0, 5.0, 5001)).pos[:, 0] - CENTER
    assert rel[:, 0].min() >= -R / 2 - 1e-15 and rel[:, 0].max() <= R / 2 + 1e-15
    assert rel[:, 1].min() >= -1e-15 and rel[:, 1].max() <= 2 * R + 1e-15
    assert np.isclose(rel[:, 0].max(), R / 2, rtol=1e-4) and np.isclose(rel[:, 1].max(), 2 * R)


def test_paper_form_does_not_start_at_rest():
    fe = FigureEight(CENTER, R=0.02, period=5.0)
    ref = fe.sample(np.array([0.0]))
    w = 2 * np.pi / 5.0
    np.testing.assert_allclose(ref.pos[0, 0], CENTER + [0, 0.02, 0])
    np.testing.assert_allclose(ref.vel[0, 0], [0.02 * w, 0.02 * w, 0.0])


def test_ramp_starts_at_center_at_rest_and_joins_eq9():
    plain = FigureEight(CENTER, ramp_time=0.0)
    ramped = FigureEight(CENTER, ramp_time=2.0)
    r0 = ramped.sample(np.array([0.0]))
    np.testing.assert_allclose(r0.pos[0, 0], CENTER, atol=1e-15)
    np.testing.assert_allclose(r0.vel[0, 0], 0.0, atol=1e-15)
    np.testing.assert_allclose(r0.acc[0, 0], 0.0, atol=1e-15)
    t = np.linspace(2.0, 9.0, 50)
    a, b = plain.sample(t), ramped.sample(t)
    for x, y in ((a.pos, b.pos), (a.vel, b.vel), (a.acc, b.acc)):
        np.testing.assert_allclose(x, y, atol=1e-15)


def test_quintic_blend_endpoints():
    s, ds, dds = quintic_blend(np.array([0.0, 1.5, 3.0]), 3.0)
    np.testing.assert_allclose(s, [0.0, 0.5, 1.0])  # symmetric S-curve
    assert ds[0] == ds[2] == 0.0 and dds[0] == dds[2] == 0.0


def test_per_run_centers():
    centers = np.array([[0.0, 0.0, 0.0], [0.1, 0.2, 0.3]])
    ref = FigureEight(centers).sample(np.array([0.0, 1.0]))
    assert ref.pos.shape == (2, 2, 3)
    np.testing.assert_allclose(ref.pos[:, 1] - ref.pos[:, 0], np.tile(centers[1], (2, 1)))


@pytest.mark.parametrize(
    "kwargs, error",
    [
        (dict(R=0.0), ConfigError),
        (dict(R=-0.01), ConfigError),
        (dict(period=0.0), ConfigError),
        (dict(ramp_time=-1.0), ConfigError),
        (dict(center=np.zeros(2)), ShapeError),
        (dict(center=np.zeros((2, 3)), n_runs=3), ShapeError),
        (dict(center=[np.nan, 0.0, 0.0]), ShapeError),
    ],
)
def test_bad_arguments_raise(kwargs, error):
    args = dict(center=CENTER)
    args.update(kwargs)
    with pytest.raises(error):
        FigureEight(**args)
