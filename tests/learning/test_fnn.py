import numpy as np
import pytest
from sklearn.compose import TransformedTargetRegressor
from sklearn.metrics import r2_score
from sklearn.pipeline import Pipeline

from phantom_ctrl.learning import BayesianMLPRegressor, make_bayesian_fnn, make_fnn


def smooth_6_to_3(n, seed):
    rng = np.random.default_rng(seed)
    x = rng.uniform(-1, 1, size=(n, 6)) * np.array([0.1, 0.1, 0.1, 0.5, 0.5, 0.5])
    y = np.column_stack([
        0.01 * np.sin(10 * x[:, 0]) + 0.005 * x[:, 3],
        5.0 * np.tanh(2 * x[:, 4]) + 20 * x[:, 1],
        300.0 * x[:, 2] * x[:, 5] + 100 * x[:, 0],
    ])
    return x, y


def test_fnn_pipeline_fits_a_smooth_function_and_scales_outputs():
    x, y = smooth_6_to_3(3000, seed=0)
    x_test, y_test = smooth_6_to_3(1000, seed=1)
    pipe = make_fnn(random_state=0).fit(x, y)
    assert isinstance(pipe, Pipeline)
    ttr = pipe.named_steps["mlp"]
    assert isinstance(ttr, TransformedTargetRegressor)
    mlp = ttr.regressor_
    assert mlp.hidden_layer_sizes == (12,) and mlp.activation == "tanh"
    assert mlp.early_stopping and mlp.validation_fraction == 0.2
    scaled = ttr.transformer_.transform(y)
    np.testing.assert_allclose(scaled.min(axis=0), -1.0)
    np.testing.assert_allclose(scaled.max(axis=0), 1.0)
    scores = r2_score(y_test, pipe.predict(x_test), multioutput="raw_values")
    assert np.all(scores > 0.95), scores


@pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")
def test_fnn_factory_is_seeded():
    x, y = smooth_6_to_3(400, seed=2)
    a = make_fnn(random_state=3, max_iter=50).fit(x, y).predict(x)
    b = make_fnn(random_state=3, max_iter=50).fit(x, y).predict(x)
    np.testing.assert_array_equal(a, b)


def test_bayesian_fnn_has_paper_defaults():
    model = make_bayesian_fnn(random_state=0, max_epochs=20)
    assert isinstance(model, BayesianMLPRegressor)
    params = model.get_params()
    assert params["hidden_layer_sizes"] == 12 and params["validation_fraction"] == 0.2
    assert params["mu"] == 0.005 and params["mu_max"] == 1e10 and params["min_grad"] == 1e-7
    x, y = smooth_6_to_3(500, seed=3)
    model.fit(x, y)
    assert model.n_params_ == 123
    assert model.validation_score_ is not None
