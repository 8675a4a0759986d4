from pathlib import Path

import numpy as np
import pytest

from phantom_ctrl.learning import BayesianMLPRegressor, CascadeForwardRegressor
from phantom_ctrl.learning.least_squares import NetLeastSquares
from phantom_ctrl.learning.network import NetLayout, errors, initnw, jacobian
from phantom_ctrl.learning.trainbr import TrainbrOptions, train_br

# Written by the trainer before the buffered, threaded NetLeastSquares (issue 31): fits of
# _reference_problem() with max_epochs=150, validation_fraction=0.2, random_state=0, n_jobs=2.
# Regenerate only on purpose, with the code the stored numbers are to pin.
REFERENCE = Path(__file__).parent / "data" / "trainbr_reference.npz"


def _reference_problem():
    rng = np.random.default_rng(31)
    x = rng.uniform(-1.0, 1.0, size=(600, 6)) * np.array([0.1, 0.1, 0.1, 0.5, 0.5, 0.5])
    y = np.column_stack([
        0.01 * np.sin(10 * x[:, 0]) + 0.004 * np.tanh(20 * x[:, 3]),
        0.05 * np.tanh(2 * x[:, 4]) + 0.2 * x[:, 1] * x[:, 5],
        0.03 * x[:, 2] * x[:, 5] + 0.1 * x[:, 0],
    ])
    return x, y + rng.standard_normal(y.shape) * np.array([2e-4, 1e-3, 5e-4])


def _packed(model):
    """The packed parameters [vec(W1 | b1), vec(W2 | b2 | W21)] from the public attributes."""
    (w1, w2), (b1, b2) = model.coefs_, model.intercepts_
    direct = [] if model.direct_coef_ is None else [model.direct_coef_.T]
    return np.concatenate([np.column_stack([w1.T, b1]).ravel(),
                           np.column_stack([w2.T, b2, *direct]).ravel()])


@pytest.mark.parametrize(("name", "cls"), [("fnn", BayesianMLPRegressor),
                                           ("cnn", CascadeForwardRegressor)])
def test_trained_network_matches_the_stored_reference(name, cls):
    ref = np.load(REFERENCE)
    x, y = _reference_problem()
    model = cls(max_epochs=150, validation_fraction=0.2, random_state=0, n_jobs=2).fit(x, y)
    w, w_ref = _packed(model), ref[f"{name}_w"]
    assert np.linalg.norm(w - w_ref) <= 1e-9 * np.linalg.norm(w_ref)
    np.testing.assert_allclose([model.gamma_, model.alpha_, model.beta_], ref[f"{name}_hyper"],
                               rtol=1e-9)
    np.testing.assert_allclose(model.loss_curve_, ref[f"{name}_loss_curve"], rtol=1e-9)
    np.testing.assert_allclose(np.diag(model.posterior_cov_), ref[f"{name}_posterior_var"],
                               rtol=1e-8)
    np.testing.assert_allclose(model.std_threshold_, ref[f"{name}_std_threshold"], rtol=1e-8)


class _DenseProblem:
    """The same least-squares problem through the dense Jacobian (no structure, no buffers)."""

    def __init__(self, layout, xs, t, gain, offset):
        self.args = layout, xs, t, gain, offset

    def sse(self, w):
        e = errors(self.args[0], w, *self.args[1:])
        return float(np.sum(e * e))

    def normal_equations(self, w):
        layout, xs, t, gain, offset = self.args
        jac, e = jacobian(layout, w, xs, gain), errors(layout, w, xs, t, gain, offset).ravel()
        return jac.T @ jac, jac.T @ e, float(e @ e)


@pytest.mark.parametrize("direct", [False, True])
@pytest.mark.parametrize("regularization", [True, False])
def test_structured_problem_trains_like_the_dense_jacobian(direct, regularization):
    rng = np.random.default_rng(5)
    layout = NetLayout(n_in=2, n_hidden=5, n_out=2, direct=direct)
    xs = rng.uniform(-1.0, 1.0, size=(300, 2))
    t = np.column_stack([np.sin(2 * xs[:, 0]) * xs[:, 1], np.tanh(3 * xs[:, 1])])
    t += 0.05 * rng.standard_normal(t.shape)
    gain, offset = np.array([0.5, 2.0]), np.array([0.1, -0.3])
    w0, options = initnw(layout, rng), TrainbrOptions(max_epochs=40,
                                                      regularization=regularization)
    dense = train_br(_DenseProblem(layout, xs, t, gain, offset), w0, t.size, options)
    with NetLeastSquares(layout, xs, t, gain, offset, n_jobs=2, chunk_rows=64) as problem:
        fast = train_br(problem, w0, t.size, options)
    assert fast.n_epochs == dense.n_epochs and fast.stop_reason == dense.stop_reason
    assert np.linalg.norm(fast.w - dense.w) <= 1e-9 * np.linalg.norm(dense.w)
    np.testing.assert_allclose(fast.loss_curve, dense.loss_curve, rtol=1e-9)
    np.testing.assert_allclose([fast.gamma, fast.alpha, fast.beta],
                               [dense.gamma, dense.alpha, dense.beta], rtol=1e-9)
