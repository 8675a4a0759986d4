"""The acceleration domain of a learned model: its estimate, training range and check."""

import numpy as np
import pytest

from phantom_ctrl.io.log import RunLog
from phantom_ctrl.learning import BayesianMLPRegressor
from phantom_ctrl.learning.domain import (
    ACC_CUTOFF_HZ,
    ACC_MARGIN,
    DomainCheck,
    acceleration_bound_of,
    acceleration_rows,
    fit_acceleration_range,
)
from phantom_ctrl.learning.uncertainty import ood_line, score_uncertainty

DT = 0.01  # [s], a 100 Hz log


def _velocity(freq_hz, amplitude, K=3000, phase=0.0):
    """Joint velocities (K, 1, 3) of sinusoids whose acceleration amplitude is known."""
    t = np.arange(K) * DT
    w = 2 * np.pi * freq_hz
    v = (amplitude / w) * np.sin(w * t + phase)[:, None, None] * np.array([1.0, 0.5, 0.2])
    return t, v


@pytest.fixture(scope="module")
def model():
    rng = np.random.default_rng(0)
    X = rng.uniform(-0.1, 0.1, size=(600, 6))
    net = BayesianMLPRegressor(4, max_epochs=30, validation_fraction=0.2, random_state=0)
    net.fit(X, np.tanh(10 * X[:, :3]) * 0.01)
    _, v = _velocity(0.2, 1.0)
    return fit_acceleration_range(net, acceleration_rows(v, DT)[:, 0])


def test_acceleration_estimate_follows_the_true_acceleration():
    """Well below the filter's cutoff, q̈ of the differenced velocity has the true amplitude
    (first-order low-pass: gain 1/√(1 + (f/f_c)²))."""
    f, A = 0.5, 2.0  # [Hz], [rad/s²]
    _, v = _velocity(f, A)
    qdd = acceleration_rows(v, DT)[500:, 0]
    gain = 1 / np.sqrt(1 + (f / ACC_CUTOFF_HZ) ** 2)
    np.testing.assert_allclose(np.abs(qdd).max(axis=0), gain * A * np.array([1, 0.5, 0.2]),
                               rtol=0.02)


def test_training_range_is_the_quantile_times_the_margin(model):
    """The stored bound per joint: just past the training amplitudes, read-only."""
    bound = acceleration_bound_of(model)
    amplitude = np.array([1.0, 0.5, 0.2]) / np.sqrt(1 + (0.2 / ACC_CUTOFF_HZ) ** 2)
    assert np.all(bound > amplitude) and np.all(bound <= ACC_MARGIN * amplitude * 1.01)
    assert not model.qdd_bound_.flags.writeable


@pytest.mark.parametrize("freq_hz, amplitude, phase", [(0.2, 1.0, 1.0), (0.1, 0.8, 0.0),
                                                       (0.3, 0.6, 2.0)])
def test_motions_inside_the_training_range_are_not_flagged(model, freq_hz, amplitude, phase):
    t, v = _velocity(freq_hz, amplitude, K=2000, phase=phase)
    check = DomainCheck(model, 1, 3, DT)
    flags = [check.step(v[k], np.zeros((1, 3))) for k in range(len(t))]
    assert not any(f["nn_ood_acc"].any() or f["nn_ood"].any() for f in flags)


@pytest.mark.parametrize("speed", [2.0, 4.0])
def test_faster_motions_are_flagged_by_the_acceleration_not_the_std(model, speed):
    """Same path, `speed` times faster: q̈ grows speed² and leaves the training range (for
    most samples at 4×); the std (zero here) never fires, so ``nn_ood`` is the acceleration."""
    t, v = _velocity(0.2 * speed, speed ** 2, K=2000)
    check = DomainCheck(model, 1, 3, DT)
    rows = [check.step(v[k], np.zeros((1, 3))) for k in range(len(t))]
    acc = np.array([r["nn_ood_acc"][0] for r in rows])
    assert not any(r["nn_ood_std"].any() for r in rows)
    np.testing.assert_array_equal(np.array([r["nn_ood"][0] for r in rows]), acc)
    assert acc.any(axis=1).mean() > (0.5 if speed == 2.0 else 0.8)


def _scored(model, v):
    from phantom_ctrl.learning.separation import attach_separation

    K = v.shape[0]
    zero = np.zeros_like(v)
    x = np.full((K, 1, 3), 0.01)
    log = RunLog(np.arange(K) * DT, {"q": zero, "v": v, "x": x, "xdot": zero,
                                     "tau_ext": zero, "tau_int": zero, "tau_hat_ndob": zero})
    return score_uncertainty(attach_separation(log, model))


def test_report_says_which_check_fired(model):
    _, slow = _velocity(0.2, 1.0, K=1000)
    _, fast = _velocity(0.8, 16.0, K=1000)
    inside, outside = _scored(model, slow), _scored(model, fast)
    assert inside.ood_acc_fraction == 0.0 and not ood_line("1×", inside).startswith("warning")
    assert outside.ood_acc_fraction > 0.8 and outside.ood_fraction >= outside.ood_acc_fraction
    line = ood_line("4×", outside)
    assert line.startswith("warning: 4×:") and "joint acceleration above the training range" in line
    assert f"{100 * outside.ood_acc_fraction:.1f} %" in line and "\n" not in line


def test_a_model_saved_without_the_range_has_the_std_check_only(model):
    import copy

    old = copy.deepcopy(model)
    del old.qdd_bound_  # as loaded from a file written before the check existed
    assert acceleration_bound_of(old) is None
    _, fast = _velocity(0.8, 16.0, K=500)
    scored = _scored(old, fast)
    assert scored.ood_acc_fraction is None
    assert "acceleration check off" in ood_line("4×", scored)
