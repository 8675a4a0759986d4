"""Separating the external disturbance: τ̂_ext = τ̂_dist − τ̂_int (the paper's framework, Fig. 2).

The observer estimates the lumped τ_dist; a model trained on free-motion data estimates the
internal part τ_int from [x, ẋ]; their difference estimates the external disturbance.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from phantom_ctrl.errors import PhantomCtrlError, ShapeError
from phantom_ctrl.io.log import NN_ACC_SIGNALS, NN_STD_SIGNALS, RunLog
from phantom_ctrl.jit import njit
from phantom_ctrl.learning.domain import DomainCheck, std_model
from phantom_ctrl.learning.features import model_inputs

__all__ = [
    "separate",
    "separate_into",
    "SeparationMetrics",
    "separation_metrics",
    "attach_separation",
    "score_log",
    "std_model",
]


def separate(tau_dist_hat: np.ndarray, tau_int_hat: np.ndarray) -> np.ndarray:
    """τ̂_ext = τ̂_dist − τ̂_int, arrays of equal shape [N·m].

    The separation of the NumPy engine and of :func:`attach_separation`; the compiled loop's
    log row and the estimator's step call :func:`separate_into`, the same difference.
    """
    a, b = np.asarray(tau_dist_hat, float), np.asarray(tau_int_hat, float)
    if a.shape != b.shape:
        raise ShapeError(f"tau_dist_hat {a.shape} and tau_int_hat {b.shape} differ in shape")
    return a - b


@njit(cache=True, _nrt=False, nogil=True)
def separate_into(tau_dist_hat, tau_int_hat, out):  # pragma: no cover - compiled
    """:func:`separate` of one sample into ``out`` (n,) [N·m], for compiled code."""
    for i in range(out.shape[0]):
        out[i] = tau_dist_hat[i] - tau_int_hat[i]


@dataclass(frozen=True)
class SeparationMetrics:
    """Per-joint scores of an external-disturbance estimate.

    Attributes:
        rmse_Nm: RMSE of τ̂_ext [N·m], shape (n,).
        nrmse: RMSE / RMS of the true τ_ext (dimensionless), shape (n,); NaN on joints the
            external disturbance does not reach (RMS below 1e-9 of the largest joint's).
        rms_true_Nm: RMS of the true τ_ext [N·m], shape (n,).
        baseline_rmse_Nm: RMSE of the observer alone used as τ̂_ext [N·m].
        baseline_nrmse: Its normalised RMSE.
    """

    rmse_Nm: np.ndarray
    nrmse: np.ndarray
    rms_true_Nm: np.ndarray
    baseline_rmse_Nm: np.ndarray
    baseline_nrmse: np.ndarray

    def as_dict(self) -> dict[str, list[float | None]]:
        """JSON-friendly form (units in the keys)."""
        return {
            k: [None if not np.isfinite(x) else float(x) for x in getattr(self, k)]
            for k in self.__dataclass_fields__
        }


#: The table cell of an NRMSE that is undefined: no external torque reaches the joint.
NO_TORQUE = "—"
#: The footnote a table with :data:`NO_TORQUE` cells carries.
NO_TORQUE_NOTE = (f"{NO_TORQUE}: no external torque reaches this joint (its true τ_ext is "
                  f"zero), so its NRMSE is undefined.")


def nrmse_cell(x: float) -> str:
    """An NRMSE [-] as a table cell in percent (one decimal), :data:`NO_TORQUE` for NaN."""
    return f"{100 * x:.1f}" if np.isfinite(x) else NO_TORQUE


def with_footnote(table: str) -> str:
    """A Markdown table, with :data:`NO_TORQUE_NOTE` below it if a cell is undefined."""
    return f"{table}\n\n{NO_TORQUE_NOTE}" if f"| {NO_TORQUE} |" in table else table


def _rms(a: np.ndarray) -> np.ndarray:
    return np.sqrt(np.mean(np.square(a), axis=0))


def separation_metrics(
    tau_ext_hat: np.ndarray, tau_ext: np.ndarray, tau_dist_hat: np.ndarray
) -> SeparationMetrics:
    """Score τ̂_ext against the truth, with the observer-alone baseline.

    Args:
        tau_ext_hat: Estimated external disturbance, shape (N, n) [N·m].
        tau_ext: True external disturbance, shape (N, n) [N·m].
        tau_dist_hat: The observer's lumped estimate (the baseline τ̂_ext), shape (N, n).
    """
    rms_true = _rms(tau_ext)
    # joints the external disturbance does not reach (round-off only) get NaN, not 1e15 %
    floor = 1e-9 * max(float(rms_true.max(initial=0.0)), np.finfo(float).tiny)
    denom = np.where(rms_true > floor, rms_true, np.nan)
    rmse = _rms(tau_ext_hat - tau_ext)
    base = _rms(tau_dist_hat - tau_ext)
    return SeparationMetrics(rmse, rmse / denom, rms_true, base, base / denom)


def attach_separation(
    log: RunLog, model: Any = None, observer: str = "ndob", tau_nn: np.ndarray | None = None
) -> RunLog:
    """Add ``tau_nn`` and ``tau_ext_hat`` = τ̂_<observer> − τ_nn to a RunLog.

    ``tau_nn`` is NN(x, ẋ) of ``model`` on the logged state as the controller saw it ([x, ẋ],
    or [x, ẋ, q, q̇] for a model with joint features:
    :func:`~phantom_ctrl.learning.features.model_inputs`), or given as an array (K, B, n) or
    (K, n) (e.g. a closed-loop NARX prediction). Valid offline whenever the model was not in
    the loop (it only separates), and then identical to logging it online.
    A model with a predictive std (:func:`std_model`) also adds ``tau_nn_std`` [N·m] and
    ``nn_ood`` (1.0 where a joint is out of the model's domain: std above its calibrated
    ``std_threshold_``, or the acceleration of the logged velocity above the training range;
    :mod:`phantom_ctrl.learning.domain`, with its reason columns), row by row as online.
    """
    key = f"tau_hat_{observer}"
    if key not in log.signals:
        raise PhantomCtrlError(f"log has no estimate {key!r}")
    K, B, n = log[key].shape
    extra: dict[str, np.ndarray] = {}
    if tau_nn is None:
        if model is None:
            raise PhantomCtrlError("attach_separation needs a model or tau_nn")
        X = model_inputs(model, *(log.measured(name).reshape(K * B, -1)
                                  for name in ("x", "xdot", "q", "v")))
        if std_model(model) is None:
            tau_nn = np.asarray(model.predict(X), dtype=float)
        else:
            tau_nn, std = model.predict(X, return_std=True)
            std = np.asarray(std, dtype=float).reshape(K, B, n)
            extra = {"tau_nn_std": std, **_domain_signals(model, log, std)}
    nn = np.asarray(tau_nn, dtype=float).reshape(K, B, n)
    stale = (*NN_STD_SIGNALS, *NN_ACC_SIGNALS)  # a model's earlier columns, replaced
    kept = {k: v for k, v in log.signals.items() if k not in stale}
    signals = dict(kept, tau_nn=nn, **extra, tau_ext_hat=separate(log[key], nn))
    return RunLog(np.array(log.t), {k: np.array(v) for k, v in signals.items()},
                  dict(log.metadata))


def _domain_signals(model: Any, log: RunLog, std: np.ndarray) -> dict[str, np.ndarray]:
    """``nn_ood`` (and the acceleration signals) of every row, checked in order as online."""
    v = log.measured("v")
    K, B, n = v.shape
    check = DomainCheck(model, B, n, float(log.t[1] - log.t[0]) if K > 1 else 1.0)
    rows = [check.step(v[k], std[k]) for k in range(K)]
    return {key: np.stack([r[key] for r in rows]) for key in rows[0]}


def score_log(log: RunLog, observer: str = "ndob", skip_s: float = 0.0, run: int = 0):
    """Separation metrics of a log with ``tau_ext_hat`` (rows with t ≥ skip_s)."""
    keep = log.t >= skip_s
    return separation_metrics(
        log["tau_ext_hat"][keep, run], log["tau_ext"][keep, run],
        log[f"tau_hat_{observer}"][keep, run],
    )
