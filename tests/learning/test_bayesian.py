import joblib
import numpy as np
import pytest
from sklearn.base import clone
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler

from phantom_ctrl.errors import ConfigError, NotFittedError, ShapeError
from phantom_ctrl.learning import BayesianMLPRegressor
from phantom_ctrl.learning.mapminmax import MapMinMax
from phantom_ctrl.learning.network import NetLayout, errors, initnw, jacobian


def noisy_sine(n, sigma, seed):
    rng = np.random.default_rng(seed)
    x = rng.uniform(-3.0, 3.0, size=(n, 1))
    return x, np.sin(x[:, 0]) + sigma * rng.standard_normal(n)


@pytest.mark.parametrize("sigma", [0.05, 0.2])
def test_recovers_noise_std_and_gamma_below_n_params(sigma):
    x, y = noisy_sine(2000, sigma, seed=1)
    model = BayesianMLPRegressor(random_state=0).fit(x, y)
    assert model.noise_std_ == pytest.approx(sigma, rel=0.10)
    assert 0 < model.gamma_ < model.n_params_ == 37
    assert model.loss_curve_.shape == (model.n_epochs_ + 1,)
    assert model.stop_reason_ in {"max_epochs", "goal", "min_grad", "mu_max"}


def test_noise_std_is_in_target_units():
    x, y = noisy_sine(1500, 0.1, seed=2)
    a = BayesianMLPRegressor(random_state=0, max_epochs=300).fit(x, y)
    b = BayesianMLPRegressor(random_state=0, max_epochs=300).fit(x, 1000.0 * y)
    assert b.noise_std_ == pytest.approx(1000.0 * a.noise_std_, rel=0.02)


def test_regularization_beats_plain_lm_when_overparametrized():
    def f(x):
        return np.sin(3.0 * x)

    x_test = np.linspace(-1.0, 1.0, 400)[:, None]
    for seed in range(3):
        rng = np.random.default_rng(seed)
        x = rng.uniform(-1.0, 1.0, size=(60, 1))
        y = f(x[:, 0]) + 0.2 * rng.standard_normal(60)
        kw = {"hidden_layer_sizes": 30, "max_epochs": 400, "random_state": seed}
        br = BayesianMLPRegressor(**kw).fit(x, y)
        lm = BayesianMLPRegressor(regularization=False, **kw).fit(x, y)
        assert br.n_params_ == 91 > 60
        mse_br = np.mean((br.predict(x_test) - f(x_test[:, 0])) ** 2)
        mse_lm = np.mean((lm.predict(x_test) - f(x_test[:, 0])) ** 2)
        assert mse_br < 0.5 * mse_lm
        assert br.gamma_ < 60


def test_deterministic_for_a_seed_and_different_for_another():
    x, y = noisy_sine(300, 0.1, seed=3)
    kw = {"max_epochs": 100}
    p0 = BayesianMLPRegressor(random_state=7, **kw).fit(x, y).predict(x)
    p1 = BayesianMLPRegressor(random_state=7, **kw).fit(x, y).predict(x)
    p2 = BayesianMLPRegressor(random_state=8, **kw).fit(x, y).predict(x)
    np.testing.assert_array_equal(p0, p1)
    assert not np.array_equal(p0, p2)


@pytest.mark.parametrize("direct", [False, True])
def test_analytic_jacobian_matches_finite_differences(direct):
    rng = np.random.default_rng(0)
    layout = NetLayout(n_in=3, n_hidden=4, n_out=2, direct=direct)
    w = initnw(layout, rng) + 0.1 * rng.standard_normal(layout.n_params)
    xs = rng.uniform(-1.0, 1.0, size=(25, 3))
    t = rng.standard_normal((25, 2))
    gain, offset = np.array([0.3, 4.0]), np.array([1.0, -2.0])
    jac = jacobian(layout, w, xs, gain)
    step = 1e-6
    fd = np.empty_like(jac)
    for i in range(layout.n_params):
        dw = np.zeros_like(w)
        dw[i] = step
        e_plus = errors(layout, w + dw, xs, t, gain, offset)
        e_minus = errors(layout, w - dw, xs, t, gain, offset)
        fd[:, i] = (e_plus - e_minus).ravel() / (2 * step)
    np.testing.assert_allclose(jac, fd, atol=1e-7, rtol=1e-6)


def test_initnw_scales_hidden_layer():
    layout = NetLayout(n_in=6, n_hidden=12, n_out=3)
    w1b, w2b = layout.unpack(initnw(layout, np.random.default_rng(0)))
    w_mag = 2 * 0.7 * 12 ** (1 / 6)
    np.testing.assert_allclose(np.linalg.norm(w1b[:, :-1], axis=1), w_mag)
    np.testing.assert_allclose(np.abs(w1b[:, -1]), w_mag * np.abs(np.linspace(-1, 1, 12)))
    assert np.all(np.abs(w2b) <= 1.0)


def test_mapminmax_handles_constant_columns():
    data = np.array([[0.0, 5.0], [2.0, 5.0], [1.0, 5.0]])
    m = MapMinMax.fit(data)
    scaled = m.transform(data)
    np.testing.assert_allclose(scaled[:, 0], [-1.0, 1.0, 0.0])
    np.testing.assert_array_equal(scaled[:, 1], 0.0)
    np.testing.assert_allclose(m.inverse(scaled), data)


def test_constant_input_and_output_columns():
    rng = np.random.default_rng(0)
    x = np.column_stack([rng.uniform(-1, 1, 200), np.full(200, 3.0)])
    y = np.column_stack([np.sin(2 * x[:, 0]), np.full(200, -4.0)])
    model = BayesianMLPRegressor(hidden_layer_sizes=5, max_epochs=200, random_state=0).fit(x, y)
    pred = model.predict(x)
    assert np.all(np.isfinite(pred))
    np.testing.assert_allclose(pred[:, 1], -4.0)
    assert np.mean((pred[:, 0] - y[:, 0]) ** 2) < 1e-3


def test_one_and_two_dimensional_targets():
    x, y = noisy_sine(200, 0.1, seed=4)
    kw = {"max_epochs": 50, "random_state": 0}
    p1 = BayesianMLPRegressor(**kw).fit(x, y).predict(x)
    p2 = BayesianMLPRegressor(**kw).fit(x, y[:, None]).predict(x)
    assert p1.shape == (200,) and p2.shape == (200, 1)
    np.testing.assert_array_equal(p1, p2[:, 0])
    y3 = np.column_stack([y, 2 * y, -y])
    assert BayesianMLPRegressor(**kw).fit(x, y3).predict(x).shape == (200, 3)


def test_sklearn_clone_params_pipeline_and_joblib(tmp_path):
    x, y = noisy_sine(200, 0.1, seed=5)
    model = BayesianMLPRegressor(hidden_layer_sizes=6, max_epochs=40, random_state=3)
    params = model.get_params()
    assert clone(model).get_params() == params
    other = BayesianMLPRegressor().set_params(**params)
    assert other.get_params() == params
    pipe = Pipeline([("std", StandardScaler()), ("net", model)]).fit(x, y)
    assert pipe.score(x, y) > 0.9
    path = tmp_path / "pipe.joblib"
    joblib.dump(pipe, path)
    np.testing.assert_array_equal(joblib.load(path).predict(x), pipe.predict(x))
    assert hasattr(pipe.named_steps["net"], "coefs_")
    assert not hasattr(clone(pipe.named_steps["net"]), "coefs_")


def test_fitted_arrays_are_read_only():
    x, y = noisy_sine(100, 0.1, seed=6)
    model = BayesianMLPRegressor(max_epochs=10, random_state=0).fit(x, y)
    with pytest.raises(ValueError):
        model.coefs_[0][0, 0] = 1.0
    with pytest.raises(ValueError):
        model.loss_curve_[0] = 1.0


def test_validation_fraction_reports_score_without_changing_training_rule():
    x, y = noisy_sine(500, 0.1, seed=7)
    model = BayesianMLPRegressor(max_epochs=200, validation_fraction=0.2, random_state=0)
    model.fit(x, y)
    assert 0.8 < model.validation_score_ <= 1.0
    assert BayesianMLPRegressor(max_epochs=5).fit(x, y).validation_score_ is None


def test_errors():
    x, y = noisy_sine(50, 0.1, seed=8)
    with pytest.raises(NotFittedError):
        BayesianMLPRegressor().predict(x)
    model = BayesianMLPRegressor(max_epochs=5, random_state=0).fit(x, y)
    with pytest.raises(ShapeError):
        model.predict(np.zeros((3, 2)))
    with pytest.raises(ShapeError):
        model.fit(x, y[:-1])
    with pytest.raises(ShapeError):
        model.fit(np.full_like(x, np.nan), y)
    with pytest.raises(ConfigError):
        BayesianMLPRegressor(hidden_layer_sizes=(4, 4))
    with pytest.raises(ConfigError):
        BayesianMLPRegressor(validation_fraction=1.0)


# --- predictive uncertainty (the evidence framework's Laplace approximation) -------------------


def _packed(net):
    """The packed parameter vector of a TanhNetwork (the NetLayout order, see network.py)."""
    w1b = np.column_stack([net.W1, net.b1])
    cols = [net.W2, net.b2] + ([net.W_direct] if net.W_direct is not None else [])
    return np.concatenate([w1b.ravel(), np.column_stack(cols).ravel()])


def _fd_output_jacobian(model, X, h=1e-6):
    """∂y/∂w (N, n_out, n_params) in target units by central differences of the forward pass."""
    from phantom_ctrl.learning.network import TanhNetwork

    net = model.tanh_network()
    layout = NetLayout(net.W1.shape[1], net.W1.shape[0], net.W2.shape[0],
                       net.W_direct is not None)
    w = _packed(net)
    cols = []
    for p in range(w.size):
        dw = np.zeros_like(w)
        dw[p] = h
        up = TanhNetwork.from_packed(layout, w + dw, model.x_map_, model.y_map_).predict(X)
        dn = TanhNetwork.from_packed(layout, w - dw, model.x_map_, model.y_map_).predict(X)
        cols.append((up - dn) / (2 * h))
    return np.stack(cols, axis=2)


def _two_outputs(n, seed, lo=-2.0, hi=2.0):
    rng = np.random.default_rng(seed)
    x = rng.uniform(lo, hi, size=(n, 1))
    clean = np.column_stack([np.sin(2 * x[:, 0]), 10.0 * np.cos(x[:, 0])])
    sigma = np.array([0.05, 0.5])
    return x, clean, clean + sigma * rng.standard_normal((n, 2)), sigma


@pytest.mark.parametrize("direct", [False, True])
def test_std_is_noise_plus_laplace_term_from_finite_differences(direct):
    x, _, y, _ = _two_outputs(120, seed=3)
    model = BayesianMLPRegressor(4, max_epochs=200, direct_connection=direct,
                                 random_state=0).fit(x, y)
    # A = ∇²F (Gauss-Newton) of F = Σ_o β_o Σe_o² + α Σw², derivatives by finite differences
    G = _fd_output_jacobian(model, x)
    beta_o = 0.5 / model.output_noise_var_
    A = 2.0 * (np.einsum("o,kop,koq->pq", beta_o, G, G) + model.alpha_ * np.eye(model.n_params_))
    L = model.hessian_cholesky_
    np.testing.assert_allclose(L @ L.T, A, rtol=1e-5, atol=1e-6 * np.abs(A).max())
    x_test = np.linspace(-3.0, 3.0, 7)[:, None]  # in and out of the training range
    g = _fd_output_jacobian(model, x_test)
    var = model.output_noise_var_ + np.einsum("kop,pq,koq->ko", g, np.linalg.inv(A), g)
    mean, std = model.predict(x_test, return_std=True)
    np.testing.assert_allclose(mean, model.predict(x_test))
    np.testing.assert_allclose(std, np.sqrt(var), rtol=1e-5)


def test_parameter_term_matches_sampling_the_weight_posterior():
    # Monte Carlo of the Laplace posterior N(ŵ, A⁻¹) through the nonlinear network, shrunk by
    # eps so the delta method holds: Var[y(ŵ + eps L⁻ᵀ z)] / eps² → gᵀ A⁻¹ g
    from phantom_ctrl.learning.network import TanhNetwork

    x, _, y, _ = _two_outputs(300, seed=4)
    model = BayesianMLPRegressor(5, max_epochs=200, random_state=0).fit(x, y)
    layout, w, L = NetLayout(1, 5, 2), _packed(model.tanh_network()), model.hessian_cholesky_
    rng, eps = np.random.default_rng(0), 1e-6
    x_test = np.linspace(-2.5, 2.5, 6)[:, None]
    draws = np.stack([
        TanhNetwork.from_packed(layout, w + eps * np.linalg.solve(L.T, rng.standard_normal(w.size)),
                                model.x_map_, model.y_map_).predict(x_test)
        for _ in range(16000)
    ])
    std = model.predict(x_test, return_std=True)[1]
    np.testing.assert_allclose(draws.var(axis=0) / eps**2, std**2 - model.output_noise_var_,
                               rtol=0.05)  # Monte Carlo: sqrt(2 / 16000) = 1.1 % per entry


def test_std_is_calibrated_on_a_known_noisy_function():
    x, _, y, sigma = _two_outputs(600, seed=5)
    model = BayesianMLPRegressor(8, max_epochs=300, validation_fraction=0.2,
                                 random_state=0).fit(x, y)
    np.testing.assert_allclose(np.sqrt(model.output_noise_var_), sigma, rtol=0.15)
    x_new, _, y_new, _ = _two_outputs(4000, seed=6)
    mean, std = model.predict(x_new, return_std=True)
    z = np.abs(y_new - mean) / std
    for k in range(2):  # per output, although trainbr pools one beta over both
        assert 0.63 <= np.mean(z[:, k] <= 1.0) <= 0.74, k
        assert 0.92 <= np.mean(z[:, k] <= 2.0) <= 0.975, k


def test_std_grows_out_of_domain_past_the_calibrated_threshold():
    x, _, y, _ = _two_outputs(400, seed=7)
    model = BayesianMLPRegressor(6, max_epochs=200, validation_fraction=0.2,
                                 random_state=0).fit(x, y)
    x_in, _, _, _ = _two_outputs(2000, seed=8)
    x_out = np.linspace(3.5, 5.0, 50)[:, None]
    std_in = model.predict(x_in, return_std=True)[1]
    std_out = model.predict(x_out, return_std=True)[1]
    assert np.mean(std_in > model.std_threshold_) <= 0.03
    assert np.all(std_out > model.std_threshold_)
    assert np.all(std_out.mean(axis=0) >= 2.0 * std_in.mean(axis=0))


def test_std_of_1d_target_is_1d_and_constant_outputs_have_none():
    x, y = noisy_sine(200, 0.1, seed=9)
    one = BayesianMLPRegressor(4, max_epochs=50, random_state=0).fit(x, y)
    mean, std = one.predict(x[:5], return_std=True)
    assert mean.shape == std.shape == (5,) and np.all(std > 0)
    two = BayesianMLPRegressor(4, max_epochs=50, random_state=0).fit(
        x, np.column_stack([y, np.full_like(y, 3.0)]))
    std2 = two.predict(x[:5], return_std=True)[1]
    assert np.all(std2[:, 0] > 0) and np.all(std2[:, 1] == 0.0)
    assert not two.hessian_cholesky_.flags.writeable


def test_std_needs_the_bayesian_posterior():
    from phantom_ctrl.errors import ModelError

    x, y = noisy_sine(100, 0.1, seed=10)
    model = BayesianMLPRegressor(3, max_epochs=20, regularization=False, random_state=0).fit(x, y)
    assert model.hessian_cholesky_ is None
    with pytest.raises(ModelError, match="regularization"):
        model.predict(x, return_std=True)
    with pytest.raises(ConfigError, match="std_quantile"):
        BayesianMLPRegressor(std_quantile=1.0)


@pytest.mark.parametrize("direct", [False, True])
@pytest.mark.parametrize("clip", [False, True])
def test_many_rows_std_is_the_compiled_steps(direct, clip):
    """The std of many rows by matrix products (the calibration's) is the loop's per-sample
    compiled step, in and out of the training range, with a constant output (std 0)."""
    import dataclasses

    from phantom_ctrl.learning.network import NetworkModel, Posterior, network_std_step

    rng = np.random.default_rng(4)
    x = rng.uniform(-1.0, 1.0, size=(80, 2))
    y = np.column_stack([np.sin(3 * x[:, 0]) * x[:, 1], np.full(80, 2.0), np.tanh(x[:, 1])])
    y[:, [0, 2]] += 0.01 * rng.standard_normal((80, 2))
    model = BayesianMLPRegressor(4, max_epochs=30, direct_connection=direct,
                                 random_state=0).fit(x, y)
    net = dataclasses.replace(model.tanh_network(), clip=clip)
    x_test = rng.uniform(-1.6, 1.6, size=(40, 2))  # some beyond the training range
    cov, noise = model.posterior_cov_, model.output_noise_var_
    mean, std = net.predict(x_test), net.std_many(x_test, cov, noise)
    step_net, post = NetworkModel(*net.step_arguments()), Posterior(cov, noise)
    work = np.empty(4 * 5 + 3 + 5 + 2)
    out, std_k = np.empty(3), np.empty(3)
    for k in range(len(x_test)):
        network_std_step(step_net, post, x_test[k], np.empty(2), np.empty(4), work, out, std_k)
        np.testing.assert_array_equal(mean[k], out)
        np.testing.assert_allclose(std[k], std_k, rtol=1e-9, atol=0)
    assert np.all(std[:, 1] == 0.0) and np.all(std[:, [0, 2]] > 0.0)
