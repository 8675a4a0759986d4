"""The learned model's domain: its std threshold and the joint accelerations it was trained on.

The network maps [x, ẋ] to τ_int, but τ_int also holds −ΔM q̈ (docs/design.md §2): a
motion whose inputs all stay inside the training range but accelerates faster than any
training motion (the figure-eight at 4× speed: q̈ 16× larger) leaves the domain in a way no
std on the inputs can see. So beside the std check there is an acceleration check:

* the joint acceleration q̈ is estimated from the measured velocity the way the sensors
  estimate the velocity from the angles (:func:`~phantom_ctrl.sensors.filtered_difference`:
  backward difference through a first-order low-pass of cutoff :data:`ACC_CUTOFF_HZ`), at
  the rate the check runs (the log rows in the simulator and offline, every call online);
* the training range is, per joint, the :data:`ACC_QUANTILE` quantile of |q̈| over the
  training rows times :data:`ACC_MARGIN` (``qdd_bound_`` on the fitted network, set by
  :func:`fit_acceleration_range`);
* a sample is out of domain on joint i when its std exceeds ``std_threshold_[i]`` or
  |q̈_i| exceeds ``qdd_bound_[i]`` (:func:`domain_check`, the one compiled check of the
  loop, the NumPy engine, :func:`~phantom_ctrl.learning.separation.attach_separation` and
  the online estimator).

A model saved without ``qdd_bound_`` (before the check existed) has the std check only.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from phantom_ctrl.errors import ModelError
from phantom_ctrl.jit import njit
from phantom_ctrl.sensors import filtered_difference, low_pass_alpha

__all__ = ["ACC_CUTOFF_HZ", "ACC_QUANTILE", "ACC_MARGIN", "acceleration_alpha",
           "acceleration_rows", "acceleration_bound", "fit_acceleration_range",
           "acceleration_bound_of", "domain_check", "DomainCheck", "std_model"]


def std_model(model: Any) -> Any | None:
    """The network in ``model`` that has a predictive std, or None.

    ``model`` itself or a FeatureRegressor's inner estimator, if it has a calibrated
    ``std_threshold_`` (a Bayesian network trained with regularisation).
    """
    inner = getattr(model, "estimator_", model)
    return inner if getattr(inner, "std_threshold_", None) is not None else None

#: Cutoff of the low-pass on the differenced velocity [Hz]: above the content of the paper's
#: trajectories (exciting: 5 harmonics of 0.1 Hz; figure-eight 0.2 Hz, 0.8 Hz at 4×), well
#: below the 50 Hz Nyquist frequency of a 100 Hz log.
ACC_CUTOFF_HZ = 5.0
#: Quantile of |q̈| over the training rows per joint: the range the training motions cover,
#: robust to a single transient row (the maximum is not).
ACC_QUANTILE = 0.999
#: Factor on that quantile: the network interpolates smoothly a little past the densest edge
#: of its data; the paper's figure-eight at 2× (4× its q̈) reaches the training range's edge
#: and stays inside, at 4× (16×) it is flagged.
ACC_MARGIN = 1.25


def acceleration_alpha(dt: float) -> float:
    """The filter coefficient α of the acceleration estimate at sample period dt [s]."""
    return low_pass_alpha(ACC_CUTOFF_HZ, dt)


@njit(cache=True)
def _rows(alpha, dt, v, out):  # pragma: no cover - compiled
    K, B, n = v.shape
    prev, filt = np.empty(n), np.zeros(n)
    for b in range(B):
        filt[:] = 0.0
        for k in range(K):
            filtered_difference(alpha, k, dt, v[k, b], prev, filt, out[k, b])


def acceleration_rows(v: np.ndarray, dt: float) -> np.ndarray:
    """The estimated joint acceleration (K, B, n) [rad/s²] of logged velocities (K, B, n).

    Every run's filter starts at zero at its first row; ``dt`` is the row period [s].
    """
    v = np.ascontiguousarray(v, dtype=float)
    out = np.zeros_like(v)
    _rows(acceleration_alpha(dt), float(dt), v, out)
    return out


def acceleration_bound(qdd: np.ndarray) -> np.ndarray:
    """Per joint, :data:`ACC_QUANTILE` of |q̈| over rows (N, n) times :data:`ACC_MARGIN`."""
    return ACC_MARGIN * np.quantile(np.abs(np.asarray(qdd, dtype=float)), ACC_QUANTILE, axis=0)


def fit_acceleration_range(model: Any, qdd: np.ndarray | None) -> Any:
    """Store the training acceleration range ``qdd_bound_`` [rad/s²] on ``model``'s network.

    ``qdd`` are the training rows' estimated accelerations (N, n) (``Dataset.qdd``); a model
    without a predictive std (:func:`std_model`), or ``qdd`` None, is returned unchanged.
    """
    net = std_model(model)
    if net is not None and qdd is not None and len(qdd):
        bound = acceleration_bound(qdd)
        bound.setflags(write=False)
        net.qdd_bound_ = bound
    return model


def acceleration_bound_of(model: Any) -> np.ndarray | None:
    """The model's training acceleration range [rad/s²] per joint, or None (check off)."""
    net = std_model(model)
    bound = getattr(net, "qdd_bound_", None) if net is not None else None
    return None if bound is None else np.asarray(bound, dtype=float)


@njit(cache=True)
def domain_check(std, threshold, qdd, bound, use_acc, flags):  # pragma: no cover - compiled
    """Per joint: flags[0] std above threshold, flags[1] |q̈| above bound, flags[2] either (0/1)."""
    for i in range(std.shape[0]):
        s = 1.0 if std[i] > threshold[i] else 0.0
        a = 1.0 if use_acc and abs(qdd[i]) > bound[i] else 0.0
        flags[0, i], flags[1, i], flags[2, i] = s, a, max(s, a)


class DomainCheck:
    """The domain check over successive samples of B runs (the NumPy engine, offline logs).

    Args:
        model: The learned model (:func:`std_model` must find its network).
        B: Number of runs.
        n: Number of joints.
        dt: Sample period [s] (the log rows').
    """

    def __init__(self, model: Any, B: int, n: int, dt: float):
        net = std_model(model)
        if net is None:
            raise ModelError("the domain check needs a network with a predictive std")
        self.threshold: np.ndarray = np.asarray(net.std_threshold_, dtype=np.float64)
        bound = acceleration_bound_of(model)
        self.acc = bound is not None
        self.bound = bound if bound is not None else np.full(n, np.inf)
        self.dt, self.alpha = float(dt), acceleration_alpha(dt)
        self._prev, self._filt = np.zeros((B, n)), np.zeros((B, n))
        self._k = 0

    def step(self, v: np.ndarray, std: np.ndarray) -> dict[str, np.ndarray]:
        """The log signals of one sample from its velocities and stds (B, n).

        ``nn_ood``, and with the model's acceleration range ``qdd_nn``, ``nn_ood_std`` and
        ``nn_ood_acc``, each (B, n).
        """
        B, n = v.shape
        qdd, flags = np.zeros((B, n)), np.zeros((B, 3, n))
        for b in range(B):
            if self.acc:
                filtered_difference(self.alpha, self._k, self.dt,
                                    np.ascontiguousarray(v[b], dtype=float), self._prev[b],
                                    self._filt[b], qdd[b])
            domain_check(np.ascontiguousarray(std[b], dtype=float), self.threshold, qdd[b],
                         self.bound, self.acc, flags[b])
        self._k += 1
        out = {"nn_ood": flags[:, 2]}
        if self.acc:
            out.update(qdd_nn=qdd, nn_ood_std=flags[:, 0], nn_ood_acc=flags[:, 1])
        return out
