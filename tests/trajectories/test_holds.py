import numpy as np
import pytest

from phantom_ctrl.errors import ConfigError, ShapeError
from phantom_ctrl.trajectories import HoldsTrajectory, Trajectory

START = np.array([0.01, -0.02, 0.005])
HALF = np.array([0.03, 0.02, 0.01])


def _traj(seed=0, **kw):
    args = dict(n_targets=4, approach_time=1.5, hold_time=1.0, n_runs=3, rng_or_seed=seed)
    args.update(kw)
    return HoldsTrajectory.random(START, HALF, **args)


def test_is_a_trajectory_with_batch_shapes():
    traj = _traj()
    assert isinstance(traj, Trajectory)
    ref = traj.sample(np.linspace(0, 12, 50))
    assert ref.space == "task"
    assert ref.pos.shape == ref.vel.shape == ref.acc.shape == (50, 3, 3)


def test_same_seed_same_bits_other_seed_other_targets():
    a, b, c = _traj(7), _traj(7), _traj(8)
    t = np.linspace(0, 10, 101)
    assert np.array_equal(a.sample(t).pos, b.sample(t).pos)
    assert not np.allclose(a.targets, c.targets)
    gen = HoldsTrajectory.random(START, HALF, 4, n_runs=3, rng_or_seed=np.random.default_rng(7))
    assert np.array_equal(gen.targets, a.targets)


def test_runs_get_different_targets():
    tg = _traj().targets
    assert not np.allclose(tg[0], tg[1])


def test_holds_are_at_rest_on_the_targets():
    traj = _traj()
    T, Ta = traj.period, traj.approach_time
    for i in range(traj.targets.shape[1]):
        t = i * T + Ta + np.linspace(0.0, traj.hold_time - 1e-9, 20)
        assert traj.is_holding(t).all()
        ref = traj.sample(t)
        np.testing.assert_array_equal(ref.vel, 0.0)
        np.testing.assert_array_equal(ref.acc, 0.0)
        np.testing.assert_allclose(ref.pos, np.broadcast_to(traj.targets[:, i], ref.pos.shape))
    after = traj.sample(np.array([100.0]))
    np.testing.assert_allclose(after.pos[0], traj.targets[:, -1])
    np.testing.assert_array_equal(after.vel, 0.0)


def test_starts_at_rest_at_the_start_point():
    ref = _traj().sample(np.array([0.0]))
    np.testing.assert_allclose(ref.pos[0], np.broadcast_to(START, (3, 3)))
    np.testing.assert_array_equal(ref.vel, 0.0)
    np.testing.assert_array_equal(ref.acc, 0.0)


def test_approach_is_c2_and_derivatives_are_consistent():
    traj = _traj()
    h = 1e-4
    t = np.arange(0.0, traj.period * 4 + 1.0, h)
    ref = traj.sample(t)
    # analytic derivatives match finite differences of the samples
    np.testing.assert_allclose(np.gradient(ref.pos, h, axis=0)[1:-1], ref.vel[1:-1], atol=1e-5)
    np.testing.assert_allclose(np.gradient(ref.vel, h, axis=0)[1:-1], ref.acc[1:-1], atol=1e-3)
    # continuity of position, velocity and acceleration: no jumps between neighbouring samples
    scale = np.abs(traj.targets).max() + 0.05
    assert np.abs(np.diff(ref.pos, axis=0)).max() < 1e-3 * scale
    assert np.abs(np.diff(ref.vel, axis=0)).max() < 1e-3 * scale
    assert np.abs(np.diff(ref.acc, axis=0)).max() < 1e-2 * scale


def test_every_approach_starts_and_ends_at_rest():
    traj = _traj()
    edges = np.concatenate([np.arange(4) * traj.period, np.arange(4) * traj.period + 1.5])
    ref = traj.sample(edges)
    np.testing.assert_allclose(ref.vel, 0.0, atol=1e-12)
    np.testing.assert_allclose(ref.acc, 0.0, atol=1e-12)


def test_stays_within_the_box():
    traj = _traj(n_targets=20)
    pos = traj.sample(np.linspace(0, 20 * traj.period, 4001)).pos
    assert np.all(pos >= START - HALF - 1e-12)
    assert np.all(pos <= START + HALF + 1e-12)


def test_joint_space_targets_are_clipped_to_the_limits():
    q0 = np.array([0.0, 1.8, 0.0])
    upper = np.array([1.5, 1.9, 2.9])
    traj = HoldsTrajectory.random(q0, 0.3, 50, space="joint", lower=-upper, upper=upper)
    assert traj.sample(np.array([1.0])).space == "joint"
    assert traj.targets[..., 1].max() <= 1.9
    assert traj.targets[..., 1].min() >= 1.5


def test_targets_are_read_only():
    traj = _traj()
    with pytest.raises(ValueError):
        traj.targets[0, 0, 0] = 1.0


def test_invalid_arguments_raise():
    with pytest.raises(ConfigError):
        HoldsTrajectory(START, np.zeros((2, 3)), space="polar")
    with pytest.raises(ConfigError):
        HoldsTrajectory(START, np.zeros((2, 3)), approach_time=0.0)
    with pytest.raises(ConfigError):
        HoldsTrajectory.random(START, -0.1, 2)
    with pytest.raises(ShapeError):
        HoldsTrajectory(START, np.zeros((2, 2)))
    with pytest.raises(ShapeError):
        HoldsTrajectory.random(START, [0.1, 0.1], 2)
