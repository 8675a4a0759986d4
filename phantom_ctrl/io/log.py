"""RunLog: the logged samples of a batch of runs, and its Parquet form.

Below the simulator and the learning code, which both read and write it.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from phantom_ctrl.errors import LogFormatError, ShapeError

__all__ = ["RunLog", "read_log", "JOINT_SIGNALS", "TASK_SIGNALS", "SENSED_JOINT_SIGNALS",
           "SENSED_TASK_SIGNALS", "REQUIRED_SIGNALS", "NN_STD_SIGNALS",
           "NN_ACC_SIGNALS", "network_signals"]

#: Per-joint (i) and per-task-axis (j) signals, in the order they appear in the Parquet columns
#: (then the per-joint estimates ``tau_hat_<observer>``, ``tau_nn``, ``tau_ext_hat``): the one
#: list the engines, the recorder and the readers share.
JOINT_SIGNALS = ("q", "v", "tau_cmd", "tau_ext", "tau_int", "tau_dist")
#: Per-joint signals of a learned model with a predictive std: ``tau_nn_std`` [N·m] and
#: ``nn_ood`` (1.0 where that joint is out of the model's domain: its std above the calibrated
#: threshold, or its acceleration outside the training range; else 0.0).
NN_STD_SIGNALS = ("tau_nn_std", "nn_ood")
#: What a model that carries its training acceleration range adds (docs/algorithms.md §12):
#: the estimated joint acceleration ``qdd_nn`` [rad/s²] the check saw, and why a sample is
#: flagged: ``nn_ood_std`` (the std) and ``nn_ood_acc`` (|q̈| above the training range), each
#: 0/1; ``nn_ood`` is their "or".
NN_ACC_SIGNALS = ("qdd_nn", "nn_ood_std", "nn_ood_acc")
TASK_SIGNALS = ("x", "xdot", "x_des", "F_ext", "F_contact")


def network_signals(separated: bool, std: bool, acc: bool) -> tuple[str, ...]:
    """A learned model's per-joint signals, in the order both engines write them.

    ``tau_nn``; ``tau_ext_hat`` when an observer's estimate is ``separated``; with a predictive
    ``std`` the :data:`NN_STD_SIGNALS`, and with the acceleration check (``acc``, only beside a
    std) the :data:`NN_ACC_SIGNALS`. The compiled loop's log row writes its columns in this
    order (``phantom_ctrl.sim.core.kernel._log``).
    """
    names = ("tau_nn",) + (("tau_ext_hat",) if separated else ())
    if std:
        names += NN_STD_SIGNALS + (NN_ACC_SIGNALS if acc else ())
    return names


#: What a run with a ``sensors:`` section adds: the measured joint state and the task state
#: computed from it (what the controller, observers and networks saw).
SENSED_JOINT_SIGNALS = ("q_meas", "v_meas")
SENSED_TASK_SIGNALS = ("x_meas", "xdot_meas")
_META_KEY = b"phantom_ctrl"


@dataclass(frozen=True)
class RunLog:
    """Logged samples of B runs, every array with shape (K, B, d).

    Attributes:
        t: Sample times, shape (K,) [s].
        signals: Named arrays (K, B, d): q [rad], v [rad/s], x, x_des [m], xdot [m/s],
            tau_cmd, tau_ext, tau_int, tau_dist [N·m], F_ext, F_contact [N], and the estimates
            ``tau_hat_<observer>``, ``tau_nn``, ``tau_ext_hat`` [N·m] when present, and with a
            model that has a predictive std ``tau_nn_std`` [N·m] and ``nn_ood`` (0/1).
        metadata: JSON-serialisable metadata (resolved config, package version, ...).
    """

    t: np.ndarray
    signals: dict[str, np.ndarray]
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.t.setflags(write=False)
        for name, a in self.signals.items():
            if a.ndim != 3 or a.shape[0] != self.t.shape[0]:
                raise ShapeError(f"signal {name!r} must have shape (K, B, d), got {a.shape}")
            a.setflags(write=False)

    @property
    def n_runs(self) -> int:
        """Number of runs B."""
        return int(next(iter(self.signals.values())).shape[1])

    def __getitem__(self, name: str) -> np.ndarray:
        """Signal ``name`` (K, B, d), read-only."""
        try:
            return self.signals[name]
        except KeyError:
            raise KeyError(f"no signal {name!r}; available: {', '.join(self.signals)}") from None

    def measured(self, name: str) -> np.ndarray:
        """Signal ``name`` as the controller saw it: ``<name>_meas`` if the run had sensors."""
        return self[f"{name}_meas"] if f"{name}_meas" in self.signals else self[name]

    def run(self, b: int) -> RunLog:
        """The log of run ``b`` alone (B = 1)."""
        sig = {k: np.array(v[:, b : b + 1]) for k, v in self.signals.items()}
        return RunLog(np.array(self.t), sig, dict(self.metadata, run=b))

    def columns(self, b: int = 0) -> dict[str, np.ndarray]:
        """Flat Parquet columns of run ``b``: t, q_1, ..., F_contact_3 (1-based indices)."""
        cols: dict[str, np.ndarray] = {"t": np.array(self.t)}
        for name, a in self.signals.items():
            for i in range(a.shape[2]):
                cols[f"{name}_{i + 1}"] = np.array(a[:, b, i])
        return cols

    def to_pandas(self, b: int = 0) -> Any:
        """Run ``b`` as a pandas DataFrame with the Parquet column names."""
        import pandas as pd

        return pd.DataFrame(self.columns(b))

    def to_parquet(self, path: str | Path, b: int = 0) -> Path:
        """Write run ``b`` to a Parquet file, metadata (config, version) in the schema."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pa.table(self.columns(b))
        meta = dict(self.metadata, run=int(self.metadata.get("run", b)))
        table = table.replace_schema_metadata({_META_KEY: json.dumps(meta, default=str)})
        path = Path(path)
        tmp = path.with_suffix(path.suffix + ".tmp")
        pq.write_table(table, tmp)
        tmp.replace(path)
        return path


#: Signals every log has: what a reader (the viewer, identification) can rely on.
REQUIRED_SIGNALS = ("q", "v")


def _read_table(path: Path) -> Any:
    import pyarrow as pa
    import pyarrow.parquet as pq

    if not path.is_file():
        raise LogFormatError(f"log file not found: {path}")
    try:
        return pq.read_table(path)
    except (pa.ArrowException, OSError) as exc:
        first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        raise LogFormatError(f"{path} is not a Parquet log: {first}") from None


def _group(path: Path, data: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """``name_i`` columns (1-based) stacked into (K, 1, d) signals."""
    groups: dict[str, list[tuple[int, np.ndarray]]] = {}
    for col, values in data.items():
        base, _, idx = col.rpartition("_")
        if not base or not idx.isdigit() or values.dtype.kind not in "biuf":
            raise LogFormatError(f"{path} is not a phantom_ctrl log: column {col!r} is not a "
                                 f"numeric <signal>_<index> column")
        groups.setdefault(base, []).append((int(idx), np.asarray(values, dtype=float)))
    missing = [s for s in REQUIRED_SIGNALS if s not in groups]
    if missing:
        raise LogFormatError(f"{path} is not a phantom_ctrl log: no {missing[0]}_* columns")
    return {
        base: np.stack([v for _, v in sorted(items)], axis=1)[:, None, :]
        for base, items in groups.items()
    }


def read_log(path: str | Path) -> RunLog:
    """Read a RunLog (one run, B = 1) written by :meth:`RunLog.to_parquet`.

    Raises:
        LogFormatError: The file is missing, is not Parquet, or lacks what a log has (the
            ``t`` column, the ``q_i``/``v_i`` columns, numeric ``<signal>_<index>`` columns),
            naming what is missing.
    """
    path = Path(path)
    table = _read_table(path)
    raw = table.schema.metadata or {}
    try:
        meta = json.loads(raw[_META_KEY]) if _META_KEY in raw else {}
    except ValueError:
        raise LogFormatError(f"{path}: the phantom_ctrl metadata is not JSON") from None
    if "t" not in table.column_names:
        raise LogFormatError(f"{path} is not a phantom_ctrl log: no 't' column")
    data = {name: table.column(name).to_numpy() for name in table.column_names}
    t = np.asarray(data.pop("t"), dtype=float)
    return RunLog(t, _group(path, data), meta)
