"""Sweep results on disk: one JSON record per run in ``DIR/runs/``, and the gathered table.

A record is reused on a rerun only if its config hash matches the run's resolved config, so a
changed base or ``fixed`` section recomputes the runs it affects. Records are written
atomically (temporary file + rename), so an interrupted sweep leaves only whole records.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any

import pandas as pd

from phantom_ctrl.sweep.run import RunOutcome
from phantom_ctrl.sweep.spec import RunSpec, Sweep, get_path

__all__ = ["RUN_COLUMNS", "load_record", "store_record", "prune_records", "build_table",
           "write_table"]

RUN_COLUMNS = ("run_id", "status", "error", "computed", "wall_s", "worker", "warnings")


def _atomic_write(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def store_record(runs_dir: Path, spec: RunSpec, outcome: RunOutcome) -> dict[str, Any]:
    """Write ``runs_dir/<run_id>.json`` for a finished run and return the record."""
    record = {
        "run_id": spec.run_id, "config_hash": spec.config_hash, "overrides": spec.overrides,
        "status": outcome.status, "error": outcome.error, "wall_s": outcome.wall_s,
        "worker": outcome.worker, "warnings": list(outcome.warnings),
        "metrics": outcome.metrics, "config": spec.resolved,
    }
    text = json.dumps(record, indent=1, sort_keys=True)  # floats round-trip exactly
    _atomic_write(runs_dir / f"{spec.run_id}.json", text.encode())
    return record


def load_record(runs_dir: Path, spec: RunSpec) -> dict[str, Any] | None:
    """The stored record of ``spec`` if there is one for the same resolved config."""
    path = runs_dir / f"{spec.run_id}.json"
    try:
        record = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(record, dict) or record.get("config_hash") != spec.config_hash:
        return None
    return record


def prune_records(runs_dir: Path, keep: set[str]) -> None:
    """Delete the stored records of runs that are not in this sweep (an earlier sweep's)."""
    if not runs_dir.is_dir():
        return
    for path in runs_dir.glob("*.json"):
        if path.stem not in keep:
            path.unlink(missing_ok=True)


def _cell(value: Any) -> Any:
    """Override value as a table cell: scalars as is, lists/mappings as JSON text."""
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    return json.dumps(value)


def _override_column(values: list[Any]) -> list[Any]:
    """One column's cells; mixed kinds (number/bool/text) all become JSON text."""
    cells = [_cell(v) for v in values]
    kinds = {type(c) if not isinstance(c, (int, float)) or isinstance(c, bool) else float
             for c in cells if c is not None}
    if len(kinds) > 1:
        cells = [None if c is None else json.dumps(c) if not isinstance(c, str) else c
                 for c in cells]
    return cells


def build_table(sweep: Sweep, records: dict[str, dict[str, Any]],
                computed: set[str]) -> pd.DataFrame:
    """One row per run in sweep order: run columns, override columns, metric columns.

    Override columns hold each run's resolved value at that key (validated and coerced, e.g.
    YAML's ``1.0e9`` string as the float it configures; the base's value where a ``list``
    entry does not set the key), lists and mappings as JSON text.

    Args:
        sweep: The expanded sweep.
        records: Run id → stored record, for every run.
        computed: Ids of the runs computed in this invocation (the rest came from storage).
    """
    rows = [records[spec.run_id] for spec in sweep.runs]
    table: dict[str, list[Any]] = {
        "run_id": [r["run_id"] for r in rows],
        "status": [r["status"] for r in rows],
        "error": [r["error"] for r in rows],
        "computed": [r["run_id"] in computed for r in rows],
        "wall_s": [float(r["wall_s"]) for r in rows],
        "worker": [str(r.get("worker", "")) for r in rows],
        "warnings": ["\n".join(r.get("warnings", [])) for r in rows],  # one line each
    }
    for key in sweep.keys:
        values = [get_path(s.resolved, key, s.overrides.get(key)) for s in sweep.runs]
        table[key] = _override_column(values)
    names = list(dict.fromkeys(k for r in rows for k in r["metrics"]))
    for name in names:
        table[name] = [_metric(r["metrics"].get(name)) for r in rows]
    return pd.DataFrame(table)


def _metric(value: Any) -> float:
    return math.nan if value is None else float(value)


def write_table(df: pd.DataFrame, path: Path, metadata: dict[str, Any]) -> Path:
    """Write the table as Parquet atomically, with ``metadata`` (JSON) in the file's schema."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pandas(df, preserve_index=False)
    meta = dict(table.schema.metadata or {})
    meta[b"phantom_ctrl.sweep"] = json.dumps(metadata, sort_keys=True).encode()
    table = table.replace_schema_metadata(meta)
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink)
    _atomic_write(path, sink.getvalue().to_pybytes())
    return path
