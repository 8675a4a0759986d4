import numpy as np
import pytest

from phantom_ctrl.errors import ShapeError
from phantom_ctrl.learning.least_squares import NetLeastSquares, normal_equations
from phantom_ctrl.learning.network import NetLayout, errors, initnw, jacobian


def _problem(direct, n_rows=25, seed=0):
    rng = np.random.default_rng(seed)
    layout = NetLayout(n_in=3, n_hidden=4, n_out=2, direct=direct)
    w = initnw(layout, rng) + 0.1 * rng.standard_normal(layout.n_params)
    xs = rng.uniform(-1.0, 1.0, size=(n_rows, 3))
    t = rng.standard_normal((n_rows, 2))
    return layout, w, xs, t, np.array([0.3, 4.0]), np.array([1.0, -2.0])


@pytest.mark.parametrize("direct", [False, True])
@pytest.mark.parametrize(("chunk_rows", "n_jobs"), [(8192, 1), (7, 1), (7, 3), (4, 2), (1, 25)])
def test_normal_equations_match_the_dense_jacobian(direct, chunk_rows, n_jobs):
    layout, w, xs, t, gain, offset = _problem(direct)
    jac = jacobian(layout, w, xs, gain)
    e = errors(layout, w, xs, t, gain, offset).ravel()
    jtj, jte, sse = normal_equations(layout, w, xs, t, gain, offset, chunk_rows=chunk_rows,
                                     n_jobs=n_jobs)
    np.testing.assert_allclose(jtj, jac.T @ jac, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(jte, jac.T @ e, rtol=1e-12, atol=1e-12)
    assert sse == pytest.approx(e @ e, rel=1e-13)
    with NetLeastSquares(layout, xs, t, gain, offset, n_jobs, chunk_rows) as problem:
        assert problem.sse(w) == pytest.approx(e @ e, rel=1e-13)


@pytest.mark.parametrize("direct", [False, True])
def test_cached_passes_equal_fresh_ones_after_other_weights(direct):
    # the trainer's order: normal equations at w0, trials at w1 (rejected) and w2 (accepted),
    # normal equations at w2; then back to w1. Every answer is the fresh computation's bits.
    layout, w0, xs, t, gain, offset = _problem(direct, n_rows=40)
    rng = np.random.default_rng(1)
    w1, w2 = (w0 + 0.05 * rng.standard_normal(w0.size) for _ in range(2))
    with NetLeastSquares(layout, xs, t, gain, offset, n_jobs=2, chunk_rows=8) as problem:
        first = problem.normal_equations(w0)
        for w in (w1, w2):
            problem.sse(w)
        at_w2 = problem.normal_equations(w2)
        at_w1 = problem.normal_equations(w1)
        posterior_gain = gain * np.array([2.0, 0.5])
        jtj_w1 = problem.jtj(w1, posterior_gain)
    for got, w in ((first, w0), (at_w2, w2), (at_w1, w1)):
        fresh = normal_equations(layout, w, xs, t, gain, offset, chunk_rows=8, n_jobs=2)
        for a, b in zip(got, fresh, strict=True):
            np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(
        jtj_w1, normal_equations(layout, w1, xs, t, posterior_gain, offset, chunk_rows=8,
                                 n_jobs=2)[0])


def test_returned_arrays_are_the_callers():
    layout, w, xs, t, gain, offset = _problem(False)
    with NetLeastSquares(layout, xs, t, gain, offset, n_jobs=2, chunk_rows=5) as problem:
        jtj, jte, _ = problem.normal_equations(w)
        kept = jtj.copy(), jte.copy()
        jtj[:] = jte[:] = np.nan  # the caller may overwrite what it got
        problem.normal_equations(w + 0.1)
        np.testing.assert_array_equal(problem.normal_equations(w)[0], kept[0])
        np.testing.assert_array_equal(problem.normal_equations(w)[1], kept[1])


def test_blocks_change_only_the_summation_order():
    layout, w, xs, t, gain, offset = _problem(True, n_rows=500, seed=3)
    ref = normal_equations(layout, w, xs, t, gain, offset)
    for chunk_rows, n_jobs in ((64, 1), (64, 2), (100, 4)):
        got = normal_equations(layout, w, xs, t, gain, offset, chunk_rows, n_jobs)
        np.testing.assert_allclose(got[0], ref[0], rtol=1e-13, atol=1e-13 * np.abs(ref[0]).max())
        np.testing.assert_allclose(got[1], ref[1], rtol=1e-12, atol=1e-13 * np.abs(ref[1]).max())
        assert got[2] == pytest.approx(ref[2], rel=1e-13)


def test_still_evaluates_after_close_and_rejects_bad_shapes():
    layout, w, xs, t, gain, offset = _problem(False)
    problem = NetLeastSquares(layout, xs, t, gain, offset, n_jobs=3, chunk_rows=4)
    before = problem.normal_equations(w)
    problem.close()
    after = problem.normal_equations(w + 0.01), problem.normal_equations(w)
    np.testing.assert_array_equal(after[1][0], before[0])
    with pytest.raises(ShapeError, match="xs"):
        NetLeastSquares(layout, xs[:, :2], t, gain, offset)
    with pytest.raises(ShapeError, match="xs"):
        NetLeastSquares(layout, xs, t[:-1], gain, offset)
    with pytest.raises(ShapeError, match="chunk_rows"):
        NetLeastSquares(layout, xs, t, gain, offset, chunk_rows=0)


def test_vectorised_tanh_is_numpys_to_round_off_at_every_range():
    from phantom_ctrl.learning.least_squares import _tanh_into

    rng = np.random.default_rng(0)
    a = np.concatenate([rng.uniform(-25.0, 25.0, 5000), rng.uniform(-1e-3, 1e-3, 500),
                        [0.0, 19.9, 20.0, 20.1, -20.1, 1e300, -1e300, np.inf, -np.inf, 5e-324]])
    got = a.copy()
    _tanh_into(got, np.empty_like(a), np.empty_like(a))
    np.testing.assert_allclose(got, np.tanh(a), rtol=0.0, atol=3e-16)
    far = np.abs(a) >= 20.0
    np.testing.assert_array_equal(got[far], np.sign(a[far]))  # exactly ±1 far out
    visible = np.abs(a) > 1e-15  # (below, 1 - exp(-2|a|) is 0 in double: tanh = 0 within 1e-15)
    np.testing.assert_array_equal(np.sign(got[visible]), np.sign(a[visible]))
    nan = np.array([np.nan, 1.0])
    _tanh_into(nan, np.empty(2), np.empty(2))
    assert np.isnan(nan[0]) and abs(nan[1] - np.tanh(1.0)) <= 3e-16
