import numpy as np
import pytest

from phantom_ctrl.errors import ConfigError, ModelError
from phantom_ctrl.model.loading import load_phantom, load_robot
from phantom_ctrl.model.phantom_analytic import PhantomAnalyticModel
from phantom_ctrl.sim.run import simulate

FIELDS = ("M", "Cv", "g", "J", "Jdot_v", "x", "xdot")


@pytest.fixture(scope="module")
def pair():
    return load_phantom(), load_phantom("analytic")


def test_closed_form_matches_pinocchio_on_a_batch(pair):
    pin_model, ana = pair
    rng = np.random.default_rng(3)
    Q, V = rng.uniform(-1.5, 1.5, (200, 3)), rng.uniform(-5, 5, (200, 3))
    a, b = ana.terms(Q, V), pin_model.terms(Q, V)
    for name in FIELDS:
        ref = getattr(b, name)
        assert np.abs(getattr(a, name) - ref).max() <= 1e-12 * max(1.0, np.abs(ref).max()), name
        assert not getattr(a, name).flags.writeable


def test_task_motion_matches_pinocchio(pair):
    pin_model, ana = pair
    rng = np.random.default_rng(4)
    Q, V, A = (rng.uniform(-1, 1, (50, 3)) for _ in range(3))
    for u, w in zip(ana.task_motion(Q, V, A), pin_model.task_motion(Q, V, A), strict=True):
        np.testing.assert_allclose(u, w, atol=1e-13)


def test_batches_below_min_batch_stay_on_pinocchio_bit_for_bit(pair):
    pin_model = pair[0]
    ana = PhantomAnalyticModel(pin_model, min_batch=4)
    Q, V = np.full((3, 3), 0.2), np.full((3, 3), -0.4)
    a, b = ana.terms(Q, V), pin_model.terms(Q, V)
    for name in FIELDS:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


def test_one_state_uses_the_closed_form_by_default(pair):
    pin_model, ana = pair
    q, v = np.array([0.3, -0.2, 0.5]), np.array([1.0, -2.0, 0.5])
    a, b = ana.terms(q, v), pin_model.terms(q, v)
    for name in FIELDS:
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=1e-12, atol=1e-15)


def test_coefficients_follow_the_published_model(pair):
    p = pair[1].parameters
    # docs/phantom-model.md §4.3 (Cavusoglu values), and the link lengths of §3
    assert p.A0 == pytest.approx(2.8328e-3, rel=1e-4)
    assert p.K == pytest.approx(9.1230e-4, rel=1e-4)
    assert p.kg3 == pytest.approx(-0.07376, rel=1e-3)
    assert (p.l1, p.l2) == pytest.approx((0.215, 0.170), abs=1e-12)


def test_other_robots_are_rejected():
    with pytest.raises(ModelError, match="3 joints"):
        PhantomAnalyticModel(load_robot("ur5"))
    with pytest.raises(ModelError, match="backend"):
        load_phantom("casadi")


def test_a_batch_simulates_the_same_on_both_backends():
    # smooth friction: with sign(v) a one-ulp difference at rest flips the Stribeck term
    cfg = {"sim": {"duration": 0.5, "engine": "numpy"}, "friction": {"smooth_velocity": 0.01},
           "trajectory": {"type": "exciting", "n_runs": 20, "seed": 3}}
    a = simulate(dict(cfg, robot={"name": "phantom", "backend": "pinocchio"}))
    b = simulate(dict(cfg, robot={"name": "phantom", "backend": "analytic"}))
    np.testing.assert_allclose(a["q"], b["q"], atol=1e-12)
    np.testing.assert_allclose(a["tau_hat_ndob"], b["tau_hat_ndob"], atol=1e-12)


def test_with_stribeck_friction_the_backends_stay_close():
    cfg = {"sim": {"duration": 0.5, "engine": "numpy"},
           "trajectory": {"type": "exciting", "n_runs": 20, "seed": 3}}
    a = simulate(dict(cfg, robot={"name": "phantom", "backend": "pinocchio"}))
    b = simulate(dict(cfg, robot={"name": "phantom", "backend": "analytic"}))
    # sign(v) at rest amplifies round-off, but the dissipative friction keeps it bounded
    assert np.abs(a["q"] - b["q"]).max() < 1e-4  # rad
    assert np.abs(a["x"] - b["x"]).max() < 1e-5  # m


def test_backend_is_phantom_only():
    with pytest.raises(ConfigError, match="robot.backend"):
        simulate({"robot": {"name": "ur5", "backend": "analytic"}, "sim": {"duration": 0.01}})


def test_auto_backend_is_analytic_for_the_phantom_and_pinocchio_elsewhere():
    from phantom_ctrl.sim.build import load_robot_cfg
    from phantom_ctrl.sim.config import RobotCfg

    assert isinstance(load_robot_cfg(RobotCfg()), PhantomAnalyticModel)
    assert not isinstance(load_robot_cfg(RobotCfg(backend="pinocchio")), PhantomAnalyticModel)
    assert not isinstance(load_robot_cfg(RobotCfg(name="ur5")), PhantomAnalyticModel)
