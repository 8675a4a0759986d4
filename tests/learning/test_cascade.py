import numpy as np
import pytest
from sklearn.base import clone

from phantom_ctrl.learning import BayesianMLPRegressor, CascadeForwardRegressor


@pytest.mark.parametrize(("n_in", "n_out"), [(6, 3), (2, 1), (4, 2)])
def test_cascade_has_n_out_times_n_in_more_parameters(n_in, n_out):
    rng = np.random.default_rng(0)
    x = rng.uniform(-1, 1, size=(80, n_in))
    y = np.tanh(x @ rng.standard_normal((n_in, n_out)))
    kw = {"max_epochs": 3, "random_state": 0}
    fnn = BayesianMLPRegressor(**kw).fit(x, y)
    cnn = CascadeForwardRegressor(**kw).fit(x, y)
    assert cnn.n_params_ - fnn.n_params_ == n_out * n_in
    assert cnn.direct_coef_.shape == (n_in, n_out) and fnn.direct_coef_ is None
    if (n_in, n_out) == (6, 3):
        assert (fnn.n_params_, cnn.n_params_) == (123, 141)


def test_cascade_captures_a_linear_term_and_is_a_clonable_estimator():
    rng = np.random.default_rng(1)
    x = rng.uniform(-1, 1, size=(400, 2))
    y = 3.0 * x[:, 0] - 2.0 * x[:, 1] + 0.3 * np.sin(4 * x[:, 0]) + 0.01 * rng.standard_normal(400)
    model = CascadeForwardRegressor(hidden_layer_sizes=6, max_epochs=300, random_state=0)
    assert "direct_connection" not in model.get_params()
    model.fit(x, y)
    assert model.score(x, y) > 0.99
    assert model.noise_std_ == pytest.approx(0.01, rel=0.3)
    twin = clone(model).fit(x, y)
    np.testing.assert_array_equal(twin.predict(x), model.predict(x))
