"""One sweep run, executed in a worker: config → flat metrics dict, failures caught.

The worker function receives only the resolved config (plain JSON data) and builds everything
from it, its own robot model included (a RobotModel is not thread-safe and is never shared
between runs or workers). Randomness comes from the seeds in the config.
"""

from __future__ import annotations

import dataclasses
import math
import os
import socket
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["RunOutcome", "execute_run", "flatten_sim_metrics", "flatten_metrics"]


@dataclass(frozen=True)
class RunOutcome:
    """What a worker sends back.

    Attributes:
        run_id: The run's id.
        status: ``"ok"`` or ``"error"``.
        error: ``"ExceptionType: message"`` for a failed run, else ``None``.
        metrics: Flat metrics, units in the names (empty for a failed run).
        wall_s: Wall time of the run [s].
        worker: ``host:pid`` of the process that ran it.
        warnings: The run's sanity warnings (:mod:`phantom_ctrl.sim.sanity`), one line each.
    """

    run_id: str
    status: str
    error: str | None
    metrics: dict[str, float]
    wall_s: float
    worker: str
    warnings: tuple[str, ...] = ()


def _float(x: Any) -> float:
    return math.nan if x is None else float(x)


def _suffixed(name: str, value: Any, tag: str) -> dict[str, float]:
    """Flatten a nested list: one column per index, 1-based (``name_j1``, ``name_j2``)."""
    if isinstance(value, (list, tuple, np.ndarray)):
        arr = list(value)
        out: dict[str, float] = {}
        for i, item in enumerate(arr):
            out.update(_suffixed(f"{name}_{tag}{i + 1}", item, "j"))
        return out
    return {name: _float(value)}


def flatten_sim_metrics(summary: dict[str, Any]) -> dict[str, float]:
    """Flatten :func:`phantom_ctrl.sim.metrics.summarize` output into scalar columns.

    Per-run lists lose their run axis for a single run (``tracking_rms_mm``) and become
    ``_r1, _r2, ...`` for a batch; per-joint lists become ``_j1, _j2, ...`` (1-based), e.g.
    ``tau_hat_ndob_rms_error_Nm_j2`` [N·m].
    """
    n_runs = int(summary.get("n_runs", 1))
    out: dict[str, float] = {}
    for key, value in summary.items():
        if isinstance(value, (list, tuple)):
            if n_runs == 1:
                out.update(_suffixed(key, value[0], "j"))
            else:
                out.update(_suffixed(key, value, "r"))
        else:
            out[key] = _float(value)
    return out


def _as_plain(value: Any) -> Any:
    if hasattr(value, "as_dict"):
        return value.as_dict()
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: getattr(value, f.name) for f in dataclasses.fields(value)}
    return value


def flatten_metrics(metrics: Any, prefix: str = "") -> dict[str, float]:
    """Flatten an experiment's metrics into scalar columns.

    Nested mappings and dataclasses (or objects with ``as_dict()``) join their keys with
    ``_``; lists and arrays (per joint) become ``_j1, _j2, ...``, e.g.
    ``figure_eight_rmse_Nm_j1`` [N·m]; ``None`` becomes NaN.
    """
    metrics = _as_plain(metrics)
    if isinstance(metrics, dict):
        out: dict[str, float] = {}
        for key, value in metrics.items():
            out.update(flatten_metrics(value, f"{prefix}_{key}" if prefix else str(key)))
        return out
    return _suffixed(prefix or "value", metrics, "j")


def _run_sim(resolved: dict[str, Any]) -> tuple[dict[str, float], list[str]]:
    import numpy as np

    from phantom_ctrl.sim.build import build
    from phantom_ctrl.sim.config import parse_config
    from phantom_ctrl.sim.metrics import summarize
    from phantom_ctrl.sim.sanity import sanity_warnings

    cfg = parse_config(resolved)
    built = build(cfg)
    log = built.simulation.run(built.q0, built.v0, rng=np.random.default_rng(cfg.sim.seed))
    return flatten_sim_metrics(summarize(log)), sanity_warnings(built, log)


def _run_experiment(resolved: dict[str, Any]) -> tuple[dict[str, float], list[str]]:
    from phantom_ctrl.errors import ConfigError
    from phantom_ctrl.experiments.registry import parse_experiment
    from phantom_ctrl.sim.sanity import experiment_warnings

    mod, base, params = parse_experiment(resolved)
    result = mod.run(params, base)
    if not hasattr(result, "metrics"):
        raise ConfigError(f"experiment {resolved['experiment']!r} has no metrics to sweep")
    return flatten_metrics(result.metrics), experiment_warnings(base, result)


def execute_run(run_id: str, resolved: dict[str, Any]) -> RunOutcome:
    """Run one resolved sim or experiment config; any exception becomes an error outcome.

    Args:
        run_id: The run's id (echoed back, results may arrive out of order).
        resolved: A validated config as JSON data (see :class:`phantom_ctrl.sweep.spec.RunSpec`).
    """
    t0 = time.perf_counter()
    worker = f"{socket.gethostname()}:{os.getpid()}"
    try:
        if "experiment" in resolved:
            metrics, warnings = _run_experiment(resolved)
        else:
            metrics, warnings = _run_sim(resolved)
    except Exception as exc:  # noqa: BLE001 - a sweep records every failure and carries on
        message = f"{type(exc).__name__}: {exc}"
        return RunOutcome(run_id, "error", message, {}, time.perf_counter() - t0, worker)
    return RunOutcome(run_id, "ok", None, metrics, time.perf_counter() - t0, worker,
                      tuple(warnings))
