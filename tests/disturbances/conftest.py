import numpy as np
import pytest

from phantom_ctrl.model.terms import DynamicsTerms


def random_terms(rng, B=4, n=3, x=None, xdot=None):
    """Dynamics terms with a random Jacobian and given (or random) end-effector state."""
    M = np.broadcast_to(np.eye(n), (B, n, n)).copy()
    return DynamicsTerms(
        M=M,
        Cv=np.zeros((B, n)),
        g=np.zeros((B, n)),
        J=rng.standard_normal((B, 3, n)),
        Jdot_v=np.zeros((B, 3)),
        x=rng.standard_normal((B, 3)) if x is None else np.asarray(x, dtype=float),
        xdot=rng.standard_normal((B, 3)) if xdot is None else np.asarray(xdot, dtype=float),
    )


@pytest.fixture
def make_terms():
    rng = np.random.default_rng(1234)

    def factory(B=4, n=3, x=None, xdot=None):
        return random_terms(rng, B, n, x, xdot)

    return factory
