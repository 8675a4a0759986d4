import numpy as np
import pytest

from phantom_ctrl.disturbances import Box, FixtureRegion, HalfSpace
from phantom_ctrl.errors import ConfigError, GainError, ShapeError

K, D = 2000.0, 5.0
POINT = np.array([0.0, 0.05, 0.0])
NORMAL = np.array([0.0, -1.0, 0.0])  # obstacle above y = 0.05, free space below


def force(fixture, x, xdot, make_terms):
    x, xdot = np.atleast_2d(x), np.atleast_2d(xdot)
    terms = make_terms(B=x.shape[0], x=x, xdot=xdot)
    eff = fixture.apply(0.0, np.zeros((x.shape[0], 3)), np.zeros((x.shape[0], 3)), terms)
    assert eff.contact
    return eff.force_task


def test_zero_force_outside(make_terms):
    hs = HalfSpace(POINT, NORMAL, K, D)
    x = np.array([[0.0, 0.0, 0.0], [0.3, 0.049, -0.2], [0.0, 0.05, 0.0]])
    F = force(hs, x, np.tile([0.0, 1.0, 0.0], (3, 1)), make_terms)  # moving toward the obstacle
    np.testing.assert_array_equal(F, 0.0)
    np.testing.assert_array_equal(hs.penetration(x), 0.0)


def test_spring_force_inside_at_rest_points_out(make_terms):
    hs = HalfSpace(POINT, NORMAL, K, D)
    depth = np.array([1e-4, 2e-3, 1e-2])
    x = np.stack([np.zeros(3), 0.05 + depth, np.zeros(3)], axis=1)
    F = force(hs, x, np.zeros((3, 3)), make_terms)
    np.testing.assert_allclose(hs.penetration(x), depth, rtol=1e-12)
    np.testing.assert_allclose(F, K * depth[:, None] * NORMAL, rtol=1e-10)
    assert np.all(F @ NORMAL > 0)  # along n, out of the obstacle


def test_never_attractive_when_leaving_fast(make_terms):
    hs = HalfSpace(POINT, NORMAL, K, D)
    x = np.array([[0.0, 0.051, 0.0]])
    F = force(hs, x, 100.0 * NORMAL[None], make_terms)  # damping alone would pull back in
    np.testing.assert_array_equal(F, 0.0)
    speeds = np.linspace(0.0, 5.0, 51)
    F = force(hs, np.tile(x, (51, 1)), speeds[:, None] * NORMAL, make_terms)
    assert np.all(F @ NORMAL >= 0.0)


def test_damping_resists_entry_and_dissipates(make_terms):
    hs = HalfSpace(POINT, NORMAL, K, D)
    x = np.tile([0.0, 0.052, 0.0], (3, 1))
    xdot = np.array([-0.2, 0.0, 0.2])[:, None] * NORMAL  # entering, at rest, leaving slowly
    fn = force(hs, x, xdot, make_terms) @ NORMAL
    assert fn[0] > fn[1] > fn[2] > 0.0
    np.testing.assert_allclose(fn, K * 0.002 - D * (xdot @ NORMAL))
    # the damping part of the force does non-positive power on the end effector
    damping_power = (fn - K * 0.002) * (xdot @ NORMAL)
    assert np.all(damping_power <= 0.0) and damping_power[0] < 0.0


def test_tangential_velocity_adds_no_force(make_terms):
    hs = HalfSpace(POINT, NORMAL, K, D)
    x = np.array([[0.0, 0.053, 0.0]])
    F = force(hs, x, np.array([[3.0, 0.0, -2.0]]), make_terms)
    np.testing.assert_allclose(F, K * 0.003 * NORMAL[None], rtol=1e-10)


def test_non_unit_normal_is_normalised():
    hs = HalfSpace(POINT, [0.0, -7.0, 0.0])
    np.testing.assert_allclose(hs.normal, NORMAL)
    region = hs.region()
    assert isinstance(region, FixtureRegion) and region.kind == "halfspace"
    np.testing.assert_allclose(region.point, POINT)


LOWER = np.array([-0.1, 0.0, -0.2])
UPPER = np.array([0.1, 0.04, 0.2])
CENTRE = 0.5 * (LOWER + UPPER)


@pytest.mark.parametrize("axis", [0, 1, 2])
@pytest.mark.parametrize("side", [-1, 1])
def test_box_depth_and_normal_on_each_face(axis, side, make_terms):
    box = Box(LOWER, UPPER, K, D)
    depth = 0.003
    x = CENTRE.copy()
    x[axis] = (UPPER if side > 0 else LOWER)[axis] - side * depth
    d, n = box.depth_normal(x[None])
    expected_n = np.zeros(3)
    expected_n[axis] = side
    np.testing.assert_allclose(d, [depth], rtol=1e-9)
    np.testing.assert_array_equal(n[0], expected_n)
    F = force(box, x, np.zeros(3), make_terms)
    np.testing.assert_allclose(F[0], K * depth * expected_n, rtol=1e-9)


def test_box_outside_is_free(make_terms):
    box = Box(LOWER, UPPER, K, D)
    x = np.array([[0.0, 0.05, 0.0], [0.2, 0.02, 0.0], [0.0, 0.02, -0.3], UPPER])
    np.testing.assert_array_equal(box.penetration(x), 0.0)
    np.testing.assert_array_equal(force(box, x, np.ones((4, 3)), make_terms), 0.0)
    assert box.region().kind == "box"


def test_box_batch_mixes_faces(make_terms):
    box = Box(LOWER, UPPER, K, D)
    x = np.array([[0.0, 0.039, 0.0], [-0.099, 0.02, 0.0], [0.0, 0.05, 0.0]])
    d, n = box.depth_normal(x)
    np.testing.assert_allclose(d, [0.001, 0.001, 0.0], atol=1e-12)
    np.testing.assert_array_equal(n[:2], [[0, 1, 0], [-1, 0, 0]])


@pytest.mark.parametrize(
    "make, error",
    [
        (lambda: HalfSpace(POINT, NORMAL, stiffness=-1.0), GainError),
        (lambda: HalfSpace(POINT, NORMAL, damping=-0.1), GainError),
        (lambda: HalfSpace(POINT, NORMAL, stiffness=np.inf), GainError),
        (lambda: HalfSpace(POINT, [0.0, 0.0, 0.0]), ConfigError),
        (lambda: HalfSpace(POINT[:2], NORMAL), ShapeError),
        (lambda: Box(UPPER, LOWER), ConfigError),
        (lambda: Box(LOWER, [0.1, 0.04]), ShapeError),
        (lambda: Box(LOWER, UPPER, stiffness=-5.0), GainError),
    ],
)
def test_bad_arguments_raise(make, error):
    with pytest.raises(error):
        make()
