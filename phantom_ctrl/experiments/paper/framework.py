"""The paper's framework end to end (Fig. 2): collect → train → separate → report.

1. Collect: ``n_train`` random exciting trajectories run in one batch with the impedance
   controller and NDOB compensation, only internal sources present (model error e, Stribeck
   friction); inputs [x, ẋ], targets τ_NDOB, sampled at the log rate (100 Hz).
2. Train the internal-disturbance model NN(x, ẋ) ≈ τ_int (Bayesian-regularised fNN by default).
3. Test on the figure-eight of Eq. (9) and on a held-out exciting trajectory, each with all four
   sources (model error, friction, 22 g payload, Eq. (8) force); τ̂_ext = τ_NDOB − NN(x, ẋ).
4. Report RMSE/NRMSE per joint against the observer-alone baseline.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field

from phantom_ctrl.io.log import RunLog
from phantom_ctrl.learning.dataset import Dataset
from phantom_ctrl.learning.domain import fit_acceleration_range
from phantom_ctrl.learning.factory import ModelCfg, make_regressor, show_training
from phantom_ctrl.learning.separation import (
    SeparationMetrics,
    attach_separation,
    nrmse_cell,
    score_log,
    with_footnote,
)
from phantom_ctrl.learning.uncertainty import UncertaintyMetrics, ood_line, score_uncertainty
from phantom_ctrl.sim.config import SimConfig, parse_config
from phantom_ctrl.sim.run import simulate
from phantom_ctrl.viz.plots import save_figure

__all__ = [
    "Params",
    "FrameworkResult",
    "training_config",
    "collect_training",
    "test_configs",
    "simulate_tests",
    "evaluate",
    "run",
    "write",
    "metrics_table",
    "training_line",
    "uncertainty_table",
]


class Params(BaseModel):
    """Framework parameters (durations [s], model error level e in [0, 1])."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    model_error: float = Field(0.1, ge=0, le=1)
    n_train: int = Field(38, ge=1)
    train_duration: float = Field(20.0, gt=0)
    test_duration: float = Field(20.0, gt=0)
    seed: int = Field(0, ge=0)
    test_seed: int = Field(1000, ge=0)
    skip_s: float = Field(0.2, ge=0)
    payload_mass: float = Field(0.022, ge=0)
    fourier_scale: float = 1.0
    observer: str = "ndob"
    model: ModelCfg = Field(default_factory=ModelCfg)


@dataclass(frozen=True)
class FrameworkResult:
    """Everything the framework produced."""

    params: Params
    train: Dataset
    model: Any
    tests: dict[str, RunLog]
    metrics: dict[str, SeparationMetrics]
    train_seconds: float

    @property
    def uncertainty(self) -> dict[str, UncertaintyMetrics]:
        """Std calibration and out-of-domain fraction per test (models with a std only)."""
        scored = {k: score_uncertainty(log, self.params.skip_s) for k, log in self.tests.items()}
        return {k: m for k, m in scored.items() if m is not None}


def _with(base: SimConfig, **sections: Any) -> SimConfig:
    raw = base.model_dump(mode="json")
    raw.update(sections)
    return parse_config(raw)


def _exciting(base: SimConfig, n_runs: int, seed: int) -> dict:
    trajectory: Any = base.trajectory  # one of the registered trajectory sections
    tr = trajectory.model_dump(mode="json") if trajectory.type == "exciting" else {}
    tr.update(type="exciting", n_runs=n_runs, seed=seed)
    return tr


def training_config(params: Params, base: SimConfig) -> SimConfig:
    """The free-motion training batch: ``n_train`` exciting runs, internal sources only."""
    return _with(
        base,
        sim=dict(base.sim.model_dump(), duration=params.train_duration),
        estimate=dict(base.estimate.model_dump(), model_error=params.model_error),
        trajectory=_exciting(base, params.n_train, params.seed),
        compensation={"source": "observer", "observer": params.observer},
        disturbances=[],
    )


def collect_training(params: Params, base: SimConfig, progress: bool = False) -> Dataset:
    """Run the free-motion training batch and return its dataset (targets τ_NDOB)."""
    from phantom_ctrl.sim.build import build

    built = build(training_config(params, base))
    log = built.simulation.run(built.q0, built.v0, progress=progress)
    return Dataset.from_log(log, params.observer, skip_s=params.skip_s)


def test_configs(params: Params, base: SimConfig) -> dict[str, SimConfig]:
    """The two test scenarios with all four sources present."""
    external = [
        {"type": "payload", "mass": params.payload_mass},
        {"type": "fourier_force", "scale": params.fourier_scale},
    ]
    common = dict(
        sim=dict(base.sim.model_dump(), duration=params.test_duration),
        estimate=dict(base.estimate.model_dump(), model_error=params.model_error),
        compensation={"source": "observer", "observer": params.observer},
        disturbances=external,
    )
    return {
        "figure_eight": _with(base, trajectory={"type": "figure_eight"}, **common),
        "exciting": _with(base, trajectory=_exciting(base, 1, params.test_seed), **common),
    }


def simulate_tests(params: Params, base: SimConfig) -> dict[str, RunLog]:
    """Run both test scenarios (NDOB compensation, all four sources); no model in the loop."""
    return {name: simulate(cfg) for name, cfg in test_configs(params, base).items()}


def evaluate(
    params: Params, model: Any, logs: dict[str, RunLog]
) -> tuple[dict[str, RunLog], dict[str, SeparationMetrics]]:
    """Attach τ̂_ext = τ̂_dist − NN(x, ẋ) to the test logs and score it per joint."""
    out = {k: attach_separation(log, model, params.observer) for k, log in logs.items()}
    return out, {k: score_log(log, params.observer, params.skip_s) for k, log in out.items()}


def run(
    params: Params,
    base: SimConfig,
    progress: bool = False,
    train: Dataset | None = None,
    tests: dict[str, RunLog] | None = None,
) -> FrameworkResult:
    """Collect, train, test (``train``/``tests`` may be passed in to reuse earlier runs).

    With ``progress`` the collection and the training show progress bars (on a terminal).
    """
    import time

    train = collect_training(params, base, progress) if train is None else train
    model = show_training(make_regressor(params.model), progress)
    t0 = time.perf_counter()
    fit_acceleration_range(model.fit(train.X, train.y), train.qdd)
    seconds = time.perf_counter() - t0
    show_training(model, False)
    tests = simulate_tests(params, base) if tests is None else tests
    logs, metrics = evaluate(params, model, tests)
    return FrameworkResult(params, train, model, logs, metrics, seconds)


def training_line(result: FrameworkResult) -> str:
    """What was trained: rows, split, epochs, stop rule, γ, hold-out error, time."""
    m, n = result.model, result.train.n_rows
    inner = getattr(m, "estimator_", m)
    line = f"trained {result.params.model.type} on {getattr(inner, 'n_train_rows_', n)} of {n} rows"
    if getattr(inner, "gamma_", None) is not None:
        line += (f", {inner.n_epochs_} epochs (stop: {inner.stop_reason_}), effective number "
                 f"of parameters γ = {inner.gamma_:.1f} of {inner.n_params_}")
    if getattr(inner, "validation_rmse_", None) is not None:
        rmse = " / ".join(f"{v:.2e}" for v in inner.validation_rmse_)
        line += f", hold-out RMSE {rmse} N·m (R² {inner.validation_score_:.4f})"
    return line + f", in {result.train_seconds:.1f} s"


def uncertainty_table(uncertainty: dict[str, UncertaintyMetrics]) -> str:
    """Markdown: per test and joint, ±1σ / ±2σ coverage of |τ̂_ext − τ_ext|, mean std, OOD.

    The out-of-domain share is of samples flagged on any joint, with the share each check
    (std, acceleration) flags.
    """
    rows = ["| test set | joint | within ±1σ [%] | within ±2σ [%] | mean std [N·m] | "
            "out of domain [% of samples] | flagged by std / by acceleration [%] |",
            "|---|---|---|---|---|---|---|"]

    def pct(x: float | None) -> str:
        return "–" if x is None else f"{100 * x:.1f}"

    for name, u in uncertainty.items():
        why = f"{pct(u.ood_std_fraction)} / {pct(u.ood_acc_fraction)}"
        for i in range(len(u.mean_std_Nm)):
            rows.append(f"| {name} | {i + 1} | {100 * u.coverage_1sigma[i]:.1f} | "
                        f"{100 * u.coverage_2sigma[i]:.1f} | {u.mean_std_Nm[i]:.2e} | "
                        f"{100 * u.ood_fraction:.1f} | {why} |")
    return "\n".join(rows)


def metrics_table(metrics: dict[str, SeparationMetrics]) -> str:
    """Markdown table: per test set and joint, RMS τ_ext, RMSE and NRMSE vs the baseline."""
    rows = ["| test set | joint | RMS true τ_ext [N·m] | RMSE NN [N·m] | NRMSE NN [%] | "
            "NRMSE observer alone [%] |", "|---|---|---|---|---|---|"]
    for name, m in metrics.items():
        for i in range(len(m.rmse_Nm)):
            rows.append(
                f"| {name} | {i + 1} | {m.rms_true_Nm[i]:.2e} | {m.rmse_Nm[i]:.2e} | "
                f"{nrmse_cell(m.nrmse[i])} | {nrmse_cell(m.baseline_nrmse[i])} |"
            )
    return with_footnote("\n".join(rows))


def _network(model: Any) -> str:
    """The palette name of a network config (its colour in the figures)."""
    return {"cascade": "cnn"}.get(str(getattr(model, "type", "")), "fnn")


def write(result: FrameworkResult, out: Path, note: str | None = None) -> str:
    """Write test logs, the trained model, the training dataset, metrics and a figure.

    ``note``: a footnote under the figure (e.g. that it comes from a quick run).
    """
    import joblib

    from phantom_ctrl.io.output import write_metrics
    from phantom_ctrl.viz.plots import plot_separation

    for name, log in result.tests.items():
        log.to_parquet(out / f"test_{name}.parquet")
    joblib.dump(result.model, out / "model.joblib")
    result.train.to_parquet(out / "dataset_train.parquet")
    table = metrics_table(result.metrics)
    unc = result.uncertainty
    inner = getattr(result.model, "estimator_", result.model)
    write_metrics(out, table + ("\n\n" + uncertainty_table(unc) if unc else ""), {
        "train_rows": result.train.n_rows, "train_seconds": result.train_seconds,
        "gamma": getattr(inner, "gamma_", None),
        **{k: m.as_dict() for k, m in result.metrics.items()},
        "uncertainty": {k: u.as_dict() for k, u in unc.items()},
    })
    fig = plot_separation(result.tests, result.params.observer, _network(result.params.model))
    save_figure(fig, out / "separation.png", note=note)
    lines = [training_line(result), table]
    if unc:
        lines += [uncertainty_table(unc), *(ood_line(k, u) for k, u in unc.items())]
    return "\n".join(lines)

