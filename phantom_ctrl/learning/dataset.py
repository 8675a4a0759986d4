"""Learning datasets: inputs [x, ẋ] and targets τ_NDOB from logged runs (paper §II-E).

A :class:`Dataset` flattens the logged samples of one or many runs (100 Hz by default) into
rows, keeps the run index and time of every row (so sequence models never cross a run
boundary), and the ground truth τ_int, τ_ext, τ_dist for scoring. It round-trips through Parquet.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from phantom_ctrl.errors import PhantomCtrlError, ShapeError
from phantom_ctrl.io.log import RunLog

__all__ = ["Dataset"]

_ARRAYS = ("X", "y", "tau_int", "tau_ext", "tau_dist")


@dataclass(frozen=True)
class Dataset:
    """Rows of (inputs, targets, truth) from logged runs.

    Attributes:
        X: Inputs [x, ẋ] in the task frame, shape (N, 6) [m, m/s].
        y: Targets, the observer's τ̂_dist, shape (N, n) [N·m].
        tau_int: True internal disturbance, shape (N, n) [N·m].
        tau_ext: True external disturbance, shape (N, n) [N·m].
        tau_dist: True lumped disturbance, shape (N, n) [N·m].
        run: Run index of every row, shape (N,).
        t: Time of every row within its run, shape (N,) [s].
        metadata: Provenance (observer, model error, config).
        qdd: Estimated joint acceleration of every row (N, n) [rad/s²], from the measured
            velocity as the learned model's domain check estimates it
            (:func:`~phantom_ctrl.learning.domain.acceleration_rows`); None if unknown
            (a dataset file written before it existed).
    """

    X: np.ndarray
    y: np.ndarray
    tau_int: np.ndarray
    tau_ext: np.ndarray
    tau_dist: np.ndarray
    run: np.ndarray
    t: np.ndarray
    metadata: dict[str, Any] = field(default_factory=dict)
    qdd: np.ndarray | None = None

    def __post_init__(self) -> None:
        N = self.X.shape[0]
        for name in (*_ARRAYS, "run", "t", "qdd"):
            a = getattr(self, name)
            if a is None:
                continue
            if a.shape[0] != N:
                raise ShapeError(f"dataset field {name} has {a.shape[0]} rows, expected {N}")
            a.setflags(write=False)

    @property
    def n_rows(self) -> int:
        """Number of rows N."""
        return int(self.X.shape[0])

    @property
    def runs(self) -> np.ndarray:
        """The distinct run indices."""
        return np.unique(self.run)

    @classmethod
    def from_log(
        cls, log: RunLog, observer: str = "ndob", skip_s: float = 0.0, run_offset: int = 0
    ) -> Dataset:
        """Flatten a RunLog of B runs; targets are ``tau_hat_<observer>``.

        Args:
            log: The logged runs.
            observer: Observer whose estimate is the target.
            skip_s: Drop the first ``skip_s`` seconds of every run (start-up transient) [s].
            run_offset: Added to the run indices (to merge datasets).
        """
        from phantom_ctrl.learning.domain import acceleration_rows

        key = f"tau_hat_{observer}"
        if key not in log.signals:
            raise PhantomCtrlError(f"log has no estimate {key!r}; run the {observer} observer")
        qdd = acceleration_rows(log.measured("v"), float(log.t[1] - log.t[0]) if
                                len(log.t) > 1 else 1.0)
        keep = log.t >= skip_s
        K, B = int(keep.sum()), log.n_runs

        def flat(a: np.ndarray) -> np.ndarray:
            a = a[keep]
            return a.transpose(1, 0, 2).reshape(K * B, a.shape[2])

        X = np.concatenate([flat(log.measured("x")), flat(log.measured("xdot"))], axis=1)
        run = np.repeat(np.arange(B) + run_offset, K)
        t = np.tile(log.t[keep], B)
        meta = {"observer": observer, "source": log.metadata.get("config", {})}
        return cls(X, flat(log[key]), flat(log["tau_int"]), flat(log["tau_ext"]),
                   flat(log["tau_dist"]), run, t, meta, flat(qdd))

    def subset(self, runs: np.ndarray | Sequence[int]) -> Dataset:
        """The rows of the given runs."""
        mask = np.isin(self.run, np.asarray(runs))
        arrays = [np.array(getattr(self, k)[mask]) for k in (*_ARRAYS, "run", "t")]
        qdd = None if self.qdd is None else np.array(self.qdd[mask])
        return Dataset(*arrays, metadata=dict(self.metadata),  # type: ignore[misc, arg-type]
                       qdd=qdd)

    def to_parquet(self, path: str | Path) -> Path:
        """Write the dataset to Parquet (columns run, t, x_j, xdot_j, y_i, tau_*_i, qdd_i)."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        cols: dict[str, np.ndarray] = {"run": self.run, "t": self.t}
        names = ["x_1", "x_2", "x_3", "xdot_1", "xdot_2", "xdot_3"]
        names += [f"x_{j + 1}" for j in range(6, self.X.shape[1])]
        for j, name in enumerate(names):
            cols[name] = self.X[:, j]
        for key in (*_ARRAYS[1:], "qdd"):
            a = getattr(self, key)
            for i in range(0 if a is None else a.shape[1]):
                cols[f"{key}_{i + 1}"] = a[:, i]
        table = pa.table(cols).replace_schema_metadata(
            {b"phantom_ctrl_dataset": json.dumps(self.metadata, default=str)}
        )
        path = Path(path)
        pq.write_table(table, path)
        return path

    @classmethod
    def from_parquet(cls, path: str | Path) -> Dataset:
        """Read a dataset written by :meth:`to_parquet`."""
        import pyarrow.parquet as pq

        path = Path(path)
        if not path.is_file():
            raise PhantomCtrlError(f"dataset file not found: {path}")
        table = pq.read_table(path)
        d = {c: table.column(c).to_numpy() for c in table.column_names}
        meta_raw = (table.schema.metadata or {}).get(b"phantom_ctrl_dataset", b"{}")
        xcols = [c for c in table.column_names if c.startswith(("x_", "xdot_"))]
        X = np.stack([d[c] for c in xcols], axis=1)

        def group(prefix: str) -> np.ndarray:
            cs = sorted((c for c in d if c.startswith(prefix + "_") and
                         c[len(prefix) + 1:].isdigit()), key=lambda c: int(c.rsplit("_", 1)[1]))
            return np.stack([d[c] for c in cs], axis=1)

        qdd = group("qdd") if "qdd_1" in d else None  # files before the domain check: None
        return cls(X, group("y"), group("tau_int"), group("tau_ext"), group("tau_dist"),
                   d["run"].astype(int), d["t"].astype(float), json.loads(meta_raw), qdd)
