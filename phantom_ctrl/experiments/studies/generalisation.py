"""Generalisation of the learned separation, with and without wider training coverage.

The framework's network (trained on the paper's exciting trajectories, base frequency 0.1 Hz,
v_max 1 rad/s, ±0.4 rad about the home posture) is tested on what a user runs next: the
figure-eight of Eq. (9) at 1×, 2× and 4× its speed, an exciting trajectory at 0.3 Hz base
frequency, and the figure-eight displaced to the edge of the training workspace. Each test has
all four sources; the table gives the NRMSE of τ̂_ext, the mean predictive std and the
fraction of samples flagged out of domain.

Remedy (``remedy``): where a test leaves the training inputs (the edge: its z lies outside
the collected range; the 0.3 Hz exciting run: a quarter of its [x, ẋ] outside), the internal
torque there was never seen; no input transformation supplies data that were never
collected, so the remedy is coverage: ``remedy_n_train`` more exciting trajectories at
``remedy_base_frequency`` with ``remedy_v_max`` / ``remedy_a_max`` and a wider
``remedy_half_range``, added to the paper's training set. It cannot help where the inputs stay
inside the training range and the error comes from what [x, ẋ] does not carry (the 4×
figure-eight: q̈ grows 16×, and with it the unlearnable ΔM q̈ and the observer's lag); the
column "inputs in training range" tells the two cases apart.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import Field

from phantom_ctrl.experiments.paper import framework as fw
from phantom_ctrl.experiments.tables import nrmse_header, nrmse_row
from phantom_ctrl.learning.dataset import Dataset
from phantom_ctrl.learning.domain import fit_acceleration_range
from phantom_ctrl.learning.factory import make_regressor
from phantom_ctrl.learning.uncertainty import (
    OOD_WARN_FRACTION,
    UncertaintyMetrics,
    ood_line,
    score_uncertainty,
)
from phantom_ctrl.sim.config import SimConfig
from phantom_ctrl.sim.run import simulate

__all__ = ["OOD_WARN_FRACTION", "Params", "GeneralisationResult", "test_configs", "run", "write",
           "metrics_table"]


class Params(fw.Params):
    """Framework parameters plus the tests and the remedy (rad, rad/s, rad/s², Hz)."""

    speeds: list[float] = Field(default_factory=lambda: [1.0, 2.0, 4.0], min_length=1)
    exciting_base_frequency: float = Field(0.3, gt=0)
    edge_q0_offset: list[float] = Field(default_factory=lambda: [0.3, 0.3, -0.3])
    remedy_n_train: int = Field(12, ge=1)
    remedy_base_frequency: float = Field(0.3, gt=0)
    remedy_v_max: float = Field(2.0, gt=0)
    remedy_a_max: float = Field(10.0, gt=0)
    remedy_half_range: float = Field(0.7, gt=0)


@dataclass(frozen=True)
class GeneralisationResult:
    """Per training set ("paper", "remedy") and test: separation and uncertainty metrics.

    ``inside``: fraction of a test's samples whose inputs [x, ẋ] all lie within the per-axis
    range of the training inputs.
    """

    metrics: dict[str, dict[str, Any]]
    uncertainty: dict[str, dict[str, UncertaintyMetrics]]
    train_rows: dict[str, int]
    inside: dict[str, dict[str, float]]


def test_configs(params: Params, base: SimConfig) -> dict[str, SimConfig]:
    """The generalisation tests, all four sources present (the framework's test setup)."""
    eight = fw.test_configs(params, base)["figure_eight"]
    excite = fw.test_configs(params, base)["exciting"]
    out = {f"figure-eight {s:g}×": fw._with(eight, trajectory={"type": "figure_eight",
                                                             "period": 5.0 / s})
           for s in params.speeds}
    tr = excite.trajectory.model_dump(mode="json")  # type: ignore[attr-defined]
    out[f"exciting {params.exciting_base_frequency:g} Hz"] = fw._with(
        excite, trajectory=dict(tr, base_frequency=params.exciting_base_frequency))
    from phantom_ctrl.model.home import home_posture
    from phantom_ctrl.sim.build import load_robot_cfg

    q0 = home_posture(load_robot_cfg(base.robot)) + params.edge_q0_offset
    robot = dict(eight.robot.model_dump(mode="json"), q0=[float(v) for v in q0])
    out["figure-eight at the edge"] = fw._with(eight, robot=robot)
    return out


def _remedy_data(params: Params, base: SimConfig, progress: bool) -> Dataset:
    tr = base.trajectory.model_dump(mode="json")  # type: ignore[attr-defined]
    tr.update(base_frequency=params.remedy_base_frequency, v_max=params.remedy_v_max,
              a_max=params.remedy_a_max, half_range=params.remedy_half_range)
    wide = fw._with(base, trajectory=tr)
    extra = params.model_copy(update={"n_train": params.remedy_n_train, "seed": params.seed + 1})
    data = fw.collect_training(extra, wide, progress)
    return replace(data, run=data.run + params.n_train)  # run indices after the paper's


def run(params: Params, base: SimConfig, progress: bool = False,
        train: Dataset | None = None) -> GeneralisationResult:
    """Train on the paper's data and on it plus the remedy data; score every test."""
    from phantom_ctrl.experiments.studies.hri_setpoint import concat

    paper = fw.collect_training(params, base, progress) if train is None else train
    sets = {"paper": paper, "remedy": concat(paper, _remedy_data(params, base, progress))}
    tests = {k: simulate(cfg) for k, cfg in test_configs(params, base).items()}
    metrics: dict[str, dict[str, Any]] = {}
    unc: dict[str, dict[str, UncertaintyMetrics]] = {}
    inside = {name: {k: _inside(data, log, params.skip_s) for k, log in tests.items()}
              for name, data in sets.items()}
    for name, data in sets.items():
        model = fit_acceleration_range(make_regressor(params.model).fit(data.X, data.y),
                                       data.qdd)
        logs, metrics[name] = fw.evaluate(params, model, tests)
        scored = {k: score_uncertainty(log, params.skip_s) for k, log in logs.items()}
        unc[name] = {k: u for k, u in scored.items() if u is not None}
    return GeneralisationResult(metrics, unc, {k: d.n_rows for k, d in sets.items()}, inside)


def _inside(data: Dataset, log: Any, skip_s: float) -> float:
    X = np.concatenate([log["x"], log["xdot"]], axis=2)[log.t >= skip_s, 0]
    lo, hi = data.X.min(axis=0), data.X.max(axis=0)
    return float(np.mean(np.all((X >= lo) & (X <= hi), axis=1)))


#: Why the std cannot flag the fast figure-eight, and what the acceleration check adds (REPORT.md).
NOTE = (
    "Std ratio: the test's mean predictive std over that of the paper's figure-eight (1×), "
    "mean over joints. The std is a function of the inputs [x, ẋ] alone (noise plus the "
    "parameter term gᵀA⁻¹g at those inputs); the 4× figure-eight's inputs all lie inside the "
    "training range (the column before), so its std cannot rise (ratio 1.0) although its "
    "error does: the error comes from −ΔM q̈ and the observer's lag, and q̈, 16× larger, is "
    "not an input. The acceleration check (docs/algorithms.md, §12) compares the joint "
    "acceleration, estimated from the measured velocity (differenced, low-pass 5 Hz), with "
    "the training range (99.9 % quantile of |q̈| over the training rows × 1.25); a sample is "
    "out of domain when either check fires, and the report says which. It is a domain "
    "check, not an error predictor: with the remedy's faster training data the 4× "
    "accelerations are inside the range and not flagged, yet the error stays, because "
    "coverage cannot teach a network on [x, ẋ] a term in q̈."
)


def _std_ratio(u: UncertaintyMetrics | None, ref: UncertaintyMetrics | None) -> str:
    if u is None or ref is None:
        return "–"
    return f"{float(np.mean(u.mean_std_Nm / ref.mean_std_Nm)):.2f}"


def _pct(x: float | None) -> str:
    return "–" if x is None else f"{100 * x:.1f}"


def metrics_table(result: GeneralisationResult) -> str:
    """Markdown per training set and test: NRMSE [%] per joint, std and out-of-domain share.

    The mean std per joint and its ratio to the paper's figure-eight (1×), the share of
    samples out of domain and the share each check (std, acceleration) flags.
    """
    n = len(next(iter(next(iter(result.metrics.values())).values())).nrmse)
    rows = [nrmse_header(["training set", "test"], n,
                         ["inputs in training range [%]", "mean std per joint [N·m]",
                          "std ratio to figure-eight 1×", "out of domain [% of samples]",
                          "flagged by std / by acceleration [%]"])]
    for name, per_test in result.metrics.items():
        ref = result.uncertainty[name].get("figure-eight 1×")
        for test, m in per_test.items():
            u = result.uncertainty[name].get(test)
            std = " / ".join(f"{v:.1e}" for v in u.mean_std_Nm) if u else "–"
            ood = _pct(u.ood_fraction) if u else "–"
            why = f"{_pct(u.ood_std_fraction)} / {_pct(u.ood_acc_fraction)}" if u else "–"
            ins = f"{100 * result.inside[name][test]:.0f}"
            rows.append(nrmse_row([name, test], m.nrmse, [ins, std, _std_ratio(u, ref), ood,
                                                          why]))
    return "\n".join(rows)


def write(result: GeneralisationResult, out: Path) -> str:
    """The table (metrics.md) and metrics.json; returns the summary with the OOD lines."""
    from phantom_ctrl.io.output import write_metrics

    table = metrics_table(result)
    write_metrics(out, table, {
        "train_rows": result.train_rows,
        **{n: {k: v.as_dict() for k, v in d.items()} for n, d in result.metrics.items()},
        "uncertainty": {n: {k: u.as_dict() for k, u in d.items()}
                        for n, d in result.uncertainty.items()},
    })
    lines = [f"{name} model: " + ood_line(test, u) for name, d in result.uncertainty.items()
             for test, u in d.items()]
    return "Generalisation (τ̂_ext NRMSE, predictive std):\n" + table + "\n" + "\n".join(lines)
