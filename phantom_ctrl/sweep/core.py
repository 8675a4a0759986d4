"""Scheduling a sweep's runs: joblib processes locally, or a Dask distributed cluster.

The command, ``python -m phantom_ctrl.sweep``, is :mod:`phantom_ctrl.commands.sweep`.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from phantom_ctrl.errors import ConfigError
from phantom_ctrl.io.output import claim_output
from phantom_ctrl.sweep.run import RunOutcome, execute_run
from phantom_ctrl.sweep.spec import RunSpec, Sweep, load_sweep
from phantom_ctrl.sweep.store import (
    build_table,
    load_record,
    prune_records,
    store_record,
    write_table,
)

__all__ = ["SweepResult", "run_sweep", "summary", "TABLE_NAME"]

TABLE_NAME = "sweep.parquet"


@dataclass(frozen=True)
class SweepResult:
    """A finished sweep.

    Attributes:
        table: One row per run, in sweep order (also written to ``path``).
        path: The Parquet file.
        n_computed: Runs computed in this invocation.
        n_cached: Runs reused from ``DIR/runs/``.
    """

    table: pd.DataFrame
    path: Path
    n_computed: int
    n_cached: int

    @property
    def n_failed(self) -> int:
        """Runs whose status is ``error``."""
        return int((self.table["status"] != "ok").sum())


@contextmanager
def _client(scheduler: str | None, local_cluster: int | None) -> Iterator[Any]:
    """A Dask client: of an existing scheduler, or of a loopback-only LocalCluster."""
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise ConfigError("a Dask cluster needs dask[distributed]: "
                          "pip install 'phantom_ctrl[dask]'") from None
    if local_cluster is None:
        with Client(scheduler) as client:
            yield client
        return
    cluster = LocalCluster(n_workers=local_cluster, threads_per_worker=1, processes=True,
                           host="127.0.0.1", dashboard_address=None)
    with cluster, Client(cluster) as client:
        yield client


def _dask_outcomes(todo: list[RunSpec], scheduler: str | None,
                   local_cluster: int | None) -> Iterator[RunOutcome]:
    """Run on Dask workers, one task per run; a lost worker is that run's error.

    The tasks go straight to the client (``submit`` + ``as_completed``): joblib's Dask backend
    runs everything in the calling process when the cluster has a single thread in total.
    """
    from dask.distributed import as_completed

    with _client(scheduler, local_cluster) as client:
        futures = {client.submit(execute_run, s.run_id, s.resolved, pure=False): s for s in todo}
        for future in as_completed(futures):
            try:
                yield future.result()
            except Exception as exc:  # noqa: BLE001 - e.g. KilledWorker: record, carry on
                message = f"{type(exc).__name__}: {exc}"
                yield RunOutcome(futures[future].run_id, "error", message, {}, math.nan, "")


def _local_outcomes(todo: list[RunSpec], n_jobs: int) -> Iterator[RunOutcome]:
    """Run in joblib (loky) worker processes, or in this process for ``n_jobs == 1``."""
    from joblib import Parallel, delayed, parallel_config

    with parallel_config(backend="loky"):
        parallel = Parallel(n_jobs=n_jobs, return_as="generator_unordered")
        yield from parallel(delayed(execute_run)(s.run_id, s.resolved) for s in todo)


def _execute(todo: list[RunSpec], n_jobs: int, scheduler: str | None,
             local_cluster: int | None, progress: bool) -> Iterator[RunOutcome]:
    """Outcomes of ``todo`` as they finish (any order), behind a tqdm bar."""
    from tqdm import tqdm

    if scheduler is not None or local_cluster is not None:
        outcomes = _dask_outcomes(todo, scheduler, local_cluster)
    else:
        outcomes = _local_outcomes(todo, n_jobs)
    yield from tqdm(outcomes, total=len(todo), desc="sweep", unit="run", disable=not progress)


def _check_backend_args(n_jobs: int, scheduler: str | None, local_cluster: int | None) -> None:
    if scheduler is not None and local_cluster is not None:
        raise ConfigError("--scheduler and --local-cluster are exclusive")
    if local_cluster is not None and local_cluster < 1:
        raise ConfigError(f"--local-cluster: need at least 1 worker, got {local_cluster}")
    if n_jobs == 0:
        raise ConfigError("--n-jobs: must be nonzero (-1 = all cores)")


def run_sweep(
    sweep: Sweep | str | Path | dict[str, Any],
    out: str | Path,
    *,
    n_jobs: int = -1,
    scheduler: str | None = None,
    local_cluster: int | None = None,
    progress: bool = False,
    retry_failed: bool = False,
) -> SweepResult:
    """Run a sweep, reusing stored runs, and write its table atomically.

    Args:
        sweep: A loaded :class:`Sweep`, a sweep YAML path, or a raw sweep mapping.
        out: Output folder: ``out/runs/<run_id>.json`` per run, ``out/sweep.parquet``.
        n_jobs: Local parallel jobs (joblib semantics: -1 = all cores, 1 = in this process);
            on Dask the cluster's worker threads set the concurrency instead.
        scheduler: Address of a Dask scheduler (``tcp://host:port``) to run on.
        local_cluster: Start a loopback-only Dask LocalCluster with this many worker
            processes (one thread each) for the sweep.
        progress: Show a tqdm progress bar.
        retry_failed: Recompute runs whose stored record is an error.

    Raises:
        ConfigError: An invalid sweep config (raised before any run starts) or backend options.
    """
    _check_backend_args(n_jobs, scheduler, local_cluster)
    if not isinstance(sweep, Sweep):
        sweep = load_sweep(sweep)
    out = claim_output(out, kind="sweep")  # before any run: refuses a foreign folder
    runs_dir = out / "runs"
    records: dict[str, dict[str, Any]] = {}
    for spec in sweep.runs:
        record = load_record(runs_dir, spec)
        if record is not None and (record["status"] == "ok" or not retry_failed):
            records[spec.run_id] = record
    todo = [spec for spec in sweep.runs if spec.run_id not in records]
    by_id = {spec.run_id: spec for spec in todo}
    for outcome in _execute(todo, n_jobs, scheduler, local_cluster, progress) if todo else ():
        records[outcome.run_id] = store_record(runs_dir, by_id[outcome.run_id], outcome)
    table = build_table(sweep, records, set(by_id))
    from phantom_ctrl import __version__

    path = write_table(table, out / TABLE_NAME, {"sweep": sweep.source, "version": __version__})
    prune_records(runs_dir, {spec.run_id for spec in sweep.runs})
    return SweepResult(table, path, len(todo), len(sweep.runs) - len(todo))


def summary(result: SweepResult) -> str:
    """Lines for the CLI: counts, and the first failures."""
    n = len(result.table)
    lines = [f"{n} runs: {result.n_computed} computed, {result.n_cached} reused; "
             f"{n - result.n_failed} ok, {result.n_failed} failed"]
    failed = result.table[result.table["status"] != "ok"]
    for run, message in list(zip(failed["run_id"], failed["error"], strict=True))[:5]:
        lines.append(f"  run {run} failed: {message}")
    warned = result.table[result.table["warnings"].astype(bool)]
    if len(warned):
        lines.append(f"{len(warned)} runs with sanity warnings (the table's warnings column)")
        for run, text in list(zip(warned["run_id"], warned["warnings"], strict=True))[:5]:
            lines.append(f"  run {run}: warning: {text.splitlines()[0]}")
    lines.append(f"table written to {result.path}")
    return "\n".join(lines)


def __getattr__(name: str) -> Any:
    if name == "main":  # the command's entry point, now phantom_ctrl.commands.sweep
        from phantom_ctrl.commands.sweep import main

        return main
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
