import numpy as np
import pytest

from identification import FrictionTerms, Regressor, base_parameters
from phantom_ctrl.model.friction import StribeckFriction
from phantom_ctrl.model.loading import load_phantom, load_robot
from phantom_ctrl.trajectories import ExcitingTrajectory

EPS = 0.01  # [rad/s] smooth sign of both the plant and the regressor


@pytest.fixture(scope="session")
def phantom():
    return load_phantom()


@pytest.fixture(scope="session")
def ur5():
    return load_robot("ur5")


@pytest.fixture(scope="session")
def phantom_friction():
    """Coulomb + viscous (Fs = Fc: no Stribeck excess), exactly linear in the parameters."""
    Fc, Fv = [0.0049, 0.0031, 0.001], [0.06, 0.048, 0.032]
    return StribeckFriction(Fc=Fc, Fs=Fc, Fv=Fv, vs=[1.0] * 3, smooth_velocity=EPS)


@pytest.fixture(scope="session")
def phantom_reg(phantom):
    return Regressor(phantom, FrictionTerms(smooth_velocity=EPS), inertial="nonzero")


@pytest.fixture(scope="session")
def phantom_base(phantom_reg):
    return base_parameters(phantom_reg, n_samples=300, seed=0)


def true_beta(reg, base, friction):
    pi = np.array(reg.reference)
    for k, name in enumerate(reg.names):
        kind, _, coord = name.rpartition(".")
        i = reg.robot.actuated_names.index(coord) if kind in ("viscous", "coulomb") else None
        if kind == "viscous":
            pi[k] = friction.Fv[i]
        elif kind == "coulomb":
            pi[k] = friction.Fc[i]
    return base.from_standard(pi)


def phantom_trajectory(seed=1, duration=20.0):
    """A random rest-to-rest series that also keeps the Phantom's tree joints in range."""
    q_center = np.array([0.0, 0.7, 0.9])
    return ExcitingTrajectory.random(
        1,
        [-1.4, 0.2, 0.4],
        [1.4, 1.2, 1.4],
        2.0,
        10.0,
        n_harmonics=5,
        base_frequency=0.2,
        duration=duration,
        margin=0.05,
        rng_or_seed=seed,
        q_center=q_center,
    )


def sample(traj, duration, rate=1000.0):
    t = np.arange(0.0, duration, 1.0 / rate)
    ref = traj.sample(t)
    return t, ref.pos[:, 0], ref.vel[:, 0], ref.acc[:, 0]


@pytest.fixture(scope="session")
def helpers():
    class H:
        pass

    h = H()
    h.true_beta, h.trajectory, h.sample = true_beta, phantom_trajectory, sample
    return h
