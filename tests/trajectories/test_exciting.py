import numpy as np
import pytest

from phantom_ctrl.errors import ConfigError, ShapeError
from phantom_ctrl.trajectories import ExcitingTrajectory, Reference, Trajectory

LOWER = np.array([-1.0, -0.5, -1.2])
UPPER = np.array([1.0, 1.0, 0.4])
V_MAX = np.array([2.0, 1.5, 2.5])
A_MAX = 5.0
MARGIN = 0.1


def make(seed=3, n_runs=6, **kw):
    return ExcitingTrajectory.random(n_runs, LOWER, UPPER, V_MAX, A_MAX, rng_or_seed=seed, **kw)


def dense(tr):
    t = np.linspace(0.0, 2.0 * tr.period, 40001)
    return t, tr.sample(t)


def test_protocol_and_shapes():
    tr = make()
    ref = tr.sample(np.linspace(0.0, 1.0, 11))
    assert isinstance(tr, Trajectory)
    assert isinstance(ref, Reference) and ref.space == "joint"
    for arr in (ref.pos, ref.vel, ref.acc):
        assert arr.shape == (11, 6, 3)
    assert tr.coefficients[0].shape == (6, 3, 5)
    assert tr.start.shape == (6, 3)


def test_same_seed_same_bits_and_generator_accepted():
    t = np.linspace(0.0, 20.0, 501)
    r1, r2 = make(seed=7).sample(t), make(seed=7).sample(t)
    r3 = ExcitingTrajectory.random(
        6, LOWER, UPPER, V_MAX, A_MAX, rng_or_seed=np.random.default_rng(7)
    ).sample(t)
    for field in ("pos", "vel", "acc"):
        a, b, c = getattr(r1, field), getattr(r2, field), getattr(r3, field)
        assert np.array_equal(a, b) and np.array_equal(a, c)
    assert not np.array_equal(make(seed=8).sample(t).pos, r1.pos)


def test_rest_to_rest_start():
    tr = make()
    ref = tr.sample(np.array([0.0]))
    assert np.max(np.abs(ref.vel[0])) < 1e-12
    assert np.max(np.abs(ref.acc[0])) < 1e-12
    np.testing.assert_allclose(ref.pos[0], tr.start, atol=1e-15)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_limits_hold_over_the_horizon(seed):
    tr = make(seed=seed, q_center=None)
    _, ref = dense(tr)
    assert np.all(ref.pos >= LOWER + MARGIN - 1e-12)
    assert np.all(ref.pos <= UPPER - MARGIN + 1e-12)
    assert np.all(np.abs(ref.vel) <= 0.9 * V_MAX + 1e-12)
    assert np.all(np.abs(ref.acc) <= 0.9 * A_MAX + 1e-12)
    # centred: the excursion from q0 stays within 0.9 (half-range - margin)
    half = 0.5 * (UPPER - LOWER) - MARGIN
    assert np.all(np.abs(ref.pos - tr.q_center) <= 0.9 * half + 1e-12)
    # the scale is tight for at least one limit per joint (exact bounds, not arbitrary shrink)
    used = np.maximum.reduce(
        [
            np.abs(ref.pos - tr.q_center).max(0) / half,
            np.abs(ref.vel).max(0) / V_MAX,
            np.abs(ref.acc).max(0) / A_MAX,
        ]
    )
    assert np.all(used > 0.2)


def test_custom_center_respected():
    center = np.array([0.5, 0.0, -0.2])
    tr = make(q_center=center)
    _, ref = dense(tr)
    dq = np.minimum(UPPER - center, center - LOWER) - MARGIN
    assert np.all(np.abs(ref.pos - center) <= 0.9 * dq + 1e-12)


def test_derivatives_match_finite_differences():
    tr = make(n_runs=2)
    t = np.linspace(0.0, 10.0, 201)
    h = 1e-5
    r, rp, rm = tr.sample(t), tr.sample(t + h), tr.sample(t - h)
    np.testing.assert_allclose((rp.pos - rm.pos) / (2 * h), r.vel, atol=1e-7)
    np.testing.assert_allclose((rp.vel - rm.vel) / (2 * h), r.acc, atol=1e-7)


def test_periodic_with_base_period():
    tr = make(n_runs=2, base_frequency=0.2)
    t = np.linspace(0.0, 3.0, 31)
    np.testing.assert_allclose(tr.sample(t + tr.period).pos, tr.sample(t).pos, atol=1e-12)


def test_runs_in_batch_differ():
    pos = make(n_runs=5).sample(np.linspace(0.0, 10.0, 101)).pos
    for i in range(5):
        for j in range(i + 1, 5):
            assert not np.allclose(pos[:, i], pos[:, j])


def test_stored_arrays_are_read_only():
    tr = make()
    a, b = tr.coefficients
    for arr in (a, b, tr.q_center):
        with pytest.raises(ValueError):
            arr[...] = 0.0


@pytest.mark.parametrize(
    "kwargs, error",
    [
        (dict(duration=-1.0), ConfigError),
        (dict(duration=0.0), ConfigError),
        (dict(v_max=0.0), ConfigError),
        (dict(v_max=-1.0), ConfigError),
        (dict(a_max=np.array([1.0, -1.0, 1.0])), ConfigError),
        (dict(v_max=np.ones(2)), ShapeError),
        (dict(q_lower=np.array([0.0, 0.0, 0.0]), q_upper=np.array([1.0, 0.0, 1.0])), ConfigError),
        (dict(q_lower=np.zeros(2)), ShapeError),
        (dict(q_center=np.zeros(2)), ShapeError),
        (dict(q_center=np.array([0.95, 0.0, 0.0])), ConfigError),
        (dict(margin=5.0), ConfigError),
        (dict(margin=-0.1), ConfigError),
        (dict(n_harmonics=1), ConfigError),
        (dict(base_frequency=0.0), ConfigError),
        (dict(n_runs=0), ConfigError),
        (dict(rng_or_seed="seed"), ConfigError),
    ],
)
def test_bad_arguments_raise(kwargs, error):
    args = dict(n_runs=2, q_lower=LOWER, q_upper=UPPER, v_max=V_MAX, a_max=A_MAX, rng_or_seed=0)
    args.update(kwargs)
    with pytest.raises(error):
        ExcitingTrajectory.random(**args)


def test_direct_constructor_validates_shapes():
    with pytest.raises(ShapeError):
        ExcitingTrajectory(np.zeros(3), np.zeros((2, 3, 4)), np.zeros((2, 3, 5)))
    with pytest.raises(ShapeError):
        ExcitingTrajectory(np.zeros(2), np.zeros((2, 3, 4)), np.zeros((2, 3, 4)))
    with pytest.raises(ShapeError):
        make().sample(np.zeros((2, 2)))


def test_a_half_range_per_joint_must_name_every_joint():
    from phantom_ctrl.sim.build import build
    from phantom_ctrl.sim.config import parse_config

    raw = {"robot": {"name": "phantom"}, "sim": {"duration": 0.01},
           "trajectory": {"type": "exciting", "half_range": [0.3, 0.3]}}
    with pytest.raises(ConfigError, match=r"half_range: expected one value or 3 values"):
        build(parse_config(raw))
