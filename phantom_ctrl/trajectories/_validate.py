"""Shared argument checks for the trajectories (times, per-run points, positive scalars)."""

from __future__ import annotations

import numpy as np

from phantom_ctrl.errors import ConfigError, ShapeError
from phantom_ctrl.model.terms import as_batch

__all__ = ["as_times", "as_runs", "positive", "run_count"]


def as_times(t: np.ndarray | list[float] | float) -> np.ndarray:
    """Validate sample times: a 1-D finite array, shape (K,) [s] (a scalar becomes K = 1)."""
    arr = np.atleast_1d(np.asarray(t, dtype=float))
    if arr.ndim != 1:
        raise ShapeError(f"t must be a 1-D array of times, got shape {np.shape(t)}")
    if not np.all(np.isfinite(arr)):
        raise ShapeError("t contains NaN or inf")
    return arr


def run_count(n_runs: int) -> int:
    """Validate a number of runs (an int >= 1)."""
    if isinstance(n_runs, bool) or not isinstance(n_runs, (int, np.integer)) or n_runs < 1:
        raise ConfigError(f"n_runs must be an integer >= 1, got {n_runs!r}")
    return int(n_runs)


def as_runs(x: np.ndarray | list[float], d: int, n_runs: int, name: str) -> np.ndarray:
    """Promote a point (d,) or per-run points (B, d) to shape (B, d).

    A single point is repeated ``n_runs`` times. Per-run points fix B; ``n_runs`` must then be 1
    (the default) or equal B.

    Raises:
        ShapeError: On a wrong shape, non-finite entries or a B that contradicts ``n_runs``.
        ConfigError: If ``n_runs`` is not an integer >= 1.
    """
    n_runs = run_count(n_runs)
    arr = as_batch(x, d, name)
    if arr.shape[0] == 1:
        return np.repeat(arr, n_runs, axis=0)
    if n_runs not in (1, arr.shape[0]):
        raise ShapeError(f"{name} has {arr.shape[0]} runs but n_runs = {n_runs}")
    return arr.copy()


def positive(value: float, name: str) -> float:
    """Validate a finite, strictly positive scalar."""
    v = float(value)
    if not np.isfinite(v) or v <= 0.0:
        raise ConfigError(f"{name} must be finite and > 0, got {value!r}")
    return v
