"""How far to trust a learned separation: std calibration and the out-of-domain report.

A log with ``tau_nn_std`` (:func:`~phantom_ctrl.learning.separation.attach_separation` with a
Bayesian network) is scored by the coverage of the external-torque error by the predictive std
(±1σ / ±2σ, a Gaussian gives 68.3 / 95.4 %) and by the fraction of samples the network flags as
out of its training domain (``nn_ood``: a joint's std above the threshold calibrated on the
held-out in-domain rows, or its acceleration above the training range,
:mod:`phantom_ctrl.learning.domain`), with the fraction each check flags. Above
:data:`OOD_WARN_FRACTION` the report is a warning.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from phantom_ctrl.io.log import RunLog

__all__ = ["OOD_WARN_FRACTION", "UncertaintyMetrics", "score_uncertainty", "ood_line"]

#: Fraction of out-of-domain samples above which the report is a warning. The threshold is
#: the 99 % quantile per joint on in-domain data, so in domain about 1-3 % of samples (any of
#: the joints) exceed it.
OOD_WARN_FRACTION = 0.05


@dataclass(frozen=True)
class UncertaintyMetrics:
    """Per-joint calibration of ``tau_nn_std`` on one log, and its out-of-domain fraction.

    Attributes:
        coverage_1sigma: Fraction of samples with |τ̂_ext − τ_ext| ≤ σ, shape (n,).
        coverage_2sigma: Fraction with |τ̂_ext − τ_ext| ≤ 2σ, shape (n,).
        mean_std_Nm: Mean predictive std [N·m], shape (n,).
        ood_fraction: Fraction of samples flagged out of domain on any joint.
        ood_std_fraction: Fraction flagged by the std (any joint); None if the log does
            not say which check fired (then it is ``ood_fraction``).
        ood_acc_fraction: Fraction flagged by the acceleration (any joint); None when the
            model carries no training acceleration range (the check is off).
    """

    coverage_1sigma: np.ndarray
    coverage_2sigma: np.ndarray
    mean_std_Nm: np.ndarray
    ood_fraction: float
    ood_std_fraction: float | None = None
    ood_acc_fraction: float | None = None

    def as_dict(self) -> dict[str, list[float] | float | None]:
        """JSON-friendly form (units in the keys)."""
        return {"coverage_1sigma": self.coverage_1sigma.tolist(),
                "coverage_2sigma": self.coverage_2sigma.tolist(),
                "mean_std_Nm": self.mean_std_Nm.tolist(), "ood_fraction": self.ood_fraction,
                "ood_std_fraction": self.ood_std_fraction,
                "ood_acc_fraction": self.ood_acc_fraction}


def score_uncertainty(log: RunLog, skip_s: float = 0.0, run: int = 0) -> UncertaintyMetrics | None:
    """Coverage and out-of-domain fraction of a separated log (None without ``tau_nn_std``)."""
    if "tau_nn_std" not in log.signals:
        return None
    keep = log.t >= skip_s
    err = np.abs(log["tau_ext_hat"][keep, run] - log["tau_ext"][keep, run])
    std = log["tau_nn_std"][keep, run]
    def share(name: str) -> float | None:
        flags = log.signals.get(name)
        return None if flags is None else float(np.mean(flags[keep, run].any(axis=1)))

    ood = share("nn_ood")
    acc = share("nn_ood_acc")
    return UncertaintyMetrics(np.mean(err <= std, axis=0), np.mean(err <= 2.0 * std, axis=0),
                              std.mean(axis=0), float(ood or 0.0),
                              share("nn_ood_std") if acc is not None else ood, acc)


def _pct(x: float | None) -> str:
    return "–" if x is None else f"{100 * x:.1f} %"


def ood_line(name: str, m: UncertaintyMetrics) -> str:
    """One line: test ``name``'s out-of-domain fraction and which check fired.

    A warning above :data:`OOD_WARN_FRACTION`.
    """
    std = m.ood_fraction if m.ood_std_fraction is None else m.ood_std_fraction
    why = f"predictive std above its calibrated threshold {_pct(std)}"
    if m.ood_acc_fraction is None:
        why += ("; acceleration check off: the model carries no training acceleration range "
                "(saved before it existed)")
    else:
        why += f", joint acceleration above the training range {_pct(m.ood_acc_fraction)}"
    pct = f"{_pct(m.ood_fraction)} of samples"
    if m.ood_fraction > OOD_WARN_FRACTION:
        return (f"warning: {name}: {pct} out of the learned model's domain ({why}); its "
                f"separation there is unreliable")
    return f"{name}: in the learned model's domain, {pct} flagged ({why})"
