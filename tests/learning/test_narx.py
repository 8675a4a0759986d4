import numpy as np
import pytest

from phantom_ctrl.errors import ShapeError
from phantom_ctrl.learning import NARXRegressor
from phantom_ctrl.learning.lags import as_sequences, lagged_features, stack_lagged


def simulate(u, y0=(0.0, 0.0)):
    y = np.zeros_like(u)
    y[:2] = np.asarray(y0)[:, None]
    for t in range(2, len(u)):
        y[t] = 0.6 * y[t - 1] - 0.2 * y[t - 2] + 0.5 * np.tanh(u[t - 1]) + 0.1 * u[t - 2]
    return y


def episodes(n_episodes, length, seed):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n_episodes):
        u = np.cumsum(rng.standard_normal((length, 1)), axis=0) * 0.1
        u = np.sin(np.linspace(0, 6, length))[:, None] + u
        out.append((u, simulate(u)))
    return out


@pytest.fixture(scope="module")
def fitted():
    data = episodes(4, 150, seed=0)
    model = NARXRegressor(hidden=6, max_epochs=150, random_state=0)
    return model.fit([u for u, _ in data], [y for _, y in data]), data


def test_closed_loop_feeds_back_its_own_outputs(fitted):
    model, _ = fitted
    u, y = episodes(1, 120, seed=1)[0]
    reference = model.predict_closed_loop(u, y)
    garbage = y.copy()
    garbage[2:] = np.nan
    np.testing.assert_array_equal(model.predict_closed_loop(u, garbage), reference)
    np.testing.assert_array_equal(model.predict_closed_loop(u, y[:2]), reference)
    shifted = model.predict_closed_loop(u, y[:2] + 0.5)
    assert np.abs(shifted[2:10] - reference[2:10]).max() > 1e-3
    np.testing.assert_array_equal(reference[:2], y[:2])


def test_closed_loop_tracks_a_stable_system(fitted):
    model, _ = fitted
    u, y = episodes(1, 200, seed=2)[0]
    free_run = model.predict_closed_loop(u, y)
    one_step = model.predict_open_loop(u, y)
    rms = np.sqrt(np.mean(y**2))
    assert np.sqrt(np.mean((free_run - y) ** 2)) < 0.1 * rms
    assert np.sqrt(np.mean((one_step - y) ** 2)) <= np.sqrt(np.mean((free_run - y) ** 2))


def test_open_loop_uses_measured_outputs(fitted):
    model, _ = fitted
    u, y = episodes(1, 50, seed=3)[0]
    y_alt = y.copy()
    y_alt[20] += 1.0
    a, b = model.predict_open_loop(u, y), model.predict_open_loop(u, y_alt)
    changed = np.flatnonzero(np.any(a != b, axis=1))
    np.testing.assert_array_equal(changed, [21, 22])  # rows whose lags see y(20)


def test_lagged_feature_layout():
    u = np.arange(10.0)[:, None]
    y = 100 + np.arange(10.0)[:, None]
    x, t = lagged_features(u, y, (1, 2), (1, 2))
    assert x.shape == (8, 4) and t.shape == (8, 1)
    np.testing.assert_array_equal(x[0], [1.0, 0.0, 101.0, 100.0])
    np.testing.assert_array_equal(t[:, 0], y[2:, 0])


def test_lags_never_cross_episode_boundaries():
    lengths = [7, 4, 9]
    episode = np.repeat(np.arange(3), lengths)
    u = (1000.0 * episode + np.arange(episode.size))[:, None]
    y = -u
    seqs = as_sequences(u, y, groups=episode)
    assert [len(s[0]) for s in seqs] == lengths
    x, t = stack_lagged(seqs, (1, 2), (1, 2), respect_boundaries=True)
    assert x.shape[0] == sum(n - 2 for n in lengths)
    owner = np.floor(-t[:, 0] / 1000.0)
    for col in range(4):
        assert np.all(np.floor(np.abs(x[:, col]) / 1000.0) == owner)
    x_naive, t_naive = stack_lagged(seqs, (1, 2), (1, 2), respect_boundaries=False)
    assert x_naive.shape[0] == episode.size - 2
    owner = np.floor(-t_naive[:, 0] / 1000.0)
    assert np.any(np.floor(np.abs(x_naive[:, 1]) / 1000.0) != owner)


def test_list_and_groups_inputs_give_the_same_model():
    data = episodes(2, 60, seed=4)
    u = np.vstack([d[0] for d in data])
    y = np.vstack([d[1] for d in data])
    groups = np.repeat([0, 1], 60)
    kw = {"hidden": 4, "max_epochs": 20, "random_state": 0}
    a = NARXRegressor(**kw).fit([d[0] for d in data], [d[1] for d in data])
    b = NARXRegressor(**kw).fit(u, y, groups=groups)
    np.testing.assert_array_equal(a.predict_closed_loop(u[:60], y[:2]),
                                  b.predict_closed_loop(u[:60], y[:2]))
    c = NARXRegressor(respect_boundaries=False, **kw).fit(u, y)
    assert c.estimator_.n_features_in_ == 4


def test_shape_errors(fitted):
    model, _ = fitted
    with pytest.raises(ShapeError):
        model.predict_closed_loop(np.zeros((10, 2)), np.zeros((2, 1)))
    with pytest.raises(ShapeError):
        model.predict_closed_loop(np.zeros((10, 1)), np.full((2, 1), np.nan))
