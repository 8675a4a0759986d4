import numpy as np
import pytest

from phantom_ctrl.errors import ConfigError, ShapeError
from phantom_ctrl.io.log import RunLog
from phantom_ctrl.learning.force import attach_force_estimate, task_force


@pytest.fixture(scope="module")
def phantom():
    from phantom_ctrl.model.loading import load_phantom

    return load_phantom()


def _well_conditioned(rng, B, m=3, n=3):
    U, _ = np.linalg.qr(rng.normal(size=(B, m, m)))
    V, _ = np.linalg.qr(rng.normal(size=(B, n, n)))
    S = np.zeros((B, m, n))
    for k in range(min(m, n)):
        S[:, k, k] = rng.uniform(0.1, 0.3, B)
    return U @ S @ V.transpose(0, 2, 1)


def test_square_jacobian_recovers_the_force():
    rng = np.random.default_rng(0)
    J = _well_conditioned(rng, 20)
    F = rng.normal(size=(20, 3))
    tau = np.einsum("bmn,bm->bn", J, F)  # τ = Jᵀ F
    np.testing.assert_allclose(task_force(J, tau), F, rtol=1e-10, atol=1e-12)


def test_redundant_jacobian_recovers_the_force():
    rng = np.random.default_rng(1)
    J = _well_conditioned(rng, 5, m=3, n=5)
    F = rng.normal(size=(5, 3))
    tau = np.einsum("bmn,bm->bn", J, F)
    np.testing.assert_allclose(task_force(J, tau), F, atol=1e-10)


def test_single_jacobian_and_broadcasting():
    J = np.diag([0.2, 0.2, 0.17])
    F = np.array([0.1, -0.2, 0.05])
    np.testing.assert_allclose(task_force(J, J.T @ F), F[None])
    taus = np.stack([J.T @ F, 2 * J.T @ F])
    np.testing.assert_allclose(task_force(J, taus), np.stack([F, 2 * F]))


def test_no_damping_above_the_threshold_equals_pinv():
    rng = np.random.default_rng(2)
    J = _well_conditioned(rng, 4)
    tau = rng.normal(size=(4, 3))
    expected = np.einsum("bmn,bn->bm", np.linalg.pinv(J.transpose(0, 2, 1)), tau)
    np.testing.assert_allclose(task_force(J, tau, damping=0.05, threshold=0.05), expected)


def _with_sigma_min(s):
    return np.diag([0.2, 0.15, s])


def test_damping_bounds_the_gain_near_a_singularity():
    lam, eps = 0.01, 0.02
    tau = np.array([0.0, 0.0, 1e-3])  # along the weakest direction
    gains = []
    for s in [0.05, 0.02, 0.01, 0.0075, 1e-3, 1e-6, 0.0]:
        F = task_force(_with_sigma_min(s), tau, damping=lam, threshold=eps)[0]
        assert np.all(np.isfinite(F))
        gains.append(abs(F[2]) / 1e-3)
    assert max(gains) <= 1 / (2 * lam * np.sqrt(1 - lam**2 / eps**2)) + 1e-9
    # exact inverse above the threshold
    assert gains[0] == pytest.approx(1 / 0.05)
    assert gains[1] == pytest.approx(1 / 0.02)
    # at an exact singularity the unobservable direction gets no force at all
    assert gains[-1] == 0.0
    # the strong directions lose only a relative (λ/σ)² to damping
    F = task_force(_with_sigma_min(1e-4), np.array([0.02, 0.03, 0.0]))[0]
    np.testing.assert_allclose(F[:2], [0.1, 0.2], rtol=(0.01 / 0.15) ** 2)


def test_undamped_near_singular_jacobian_blows_up_damped_does_not():
    tau = np.array([0.0, 0.0, 1e-3])
    J = _with_sigma_min(1e-7)
    assert abs(task_force(J, tau, damping=0.0)[0, 2]) > 1e3
    assert abs(task_force(J, tau)[0, 2]) < 0.1


def test_phantom_jacobian(phantom):
    q = np.array([[0.0, 0.0, 0.0], [0.3, 0.4, -0.2], [-0.5, 0.9, 0.6]])
    J = phantom.jacobian(q)
    F = np.array([[0.2, 0.0, 0.0], [0.0, -0.1, 0.05], [0.03, 0.04, -0.2]])
    np.testing.assert_allclose(task_force(J, np.einsum("bmn,bm->bn", J, F)), F, atol=1e-12)


def test_attach_force_estimate_adds_columns(phantom):
    K, B = 5, 2
    rng = np.random.default_rng(3)
    q = rng.uniform(-0.3, 0.3, size=(K, B, 3))
    F = rng.normal(size=(K, B, 3)) * 0.1
    J = phantom.jacobian(q.reshape(-1, 3)).reshape(K, B, 3, 3)
    tau = np.einsum("kbmn,kbm->kbn", J, F)
    log = RunLog(np.arange(K) * 0.01, {"q": q, "tau_ext_hat": tau})
    out = attach_force_estimate(log, phantom)
    np.testing.assert_allclose(out["F_ext_hat"], F, atol=1e-12)
    assert "F_ext_hat_3" in out.columns(1)
    assert "F_ext_hat" not in log.signals  # the input log is untouched
    with pytest.raises(ValueError):
        out["F_ext_hat"][0, 0, 0] = 1.0


def test_errors():
    with pytest.raises(ShapeError):
        task_force(np.eye(3), np.ones(4))
    with pytest.raises(ShapeError):
        task_force(np.ones((2, 3, 3)), np.ones((3, 3)))
    with pytest.raises(ConfigError):
        task_force(np.eye(3), np.ones(3), damping=-1.0)
    with pytest.raises(ShapeError):
        attach_force_estimate(RunLog(np.zeros(1), {"q": np.zeros((1, 1, 3))}), None)
