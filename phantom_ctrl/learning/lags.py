"""Tapped delay lines: lagged regressors for NARX (MATLAB ``preparets``, docs/algorithms.md §5).

For delays ``(1, 2)`` on both the exogenous input ``u`` and the fed-back output ``y`` the row
for time ``t`` is ``[u(t-1), u(t-2), y(t-1), y(t-2)]`` with target ``y(t)``; the first
``max(delay)`` samples of every sequence have no complete history and are dropped. Delays are
in samples (10 ms at the paper's 100 Hz logging), not seconds.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from phantom_ctrl.errors import ShapeError

__all__ = ["as_sequences", "lagged_features", "stack_lagged"]

FloatArray = NDArray[np.float64]
Sequences = list[tuple[FloatArray, FloatArray]]


def _column(data: Any, name: str) -> FloatArray:
    arr = np.asarray(data, dtype=float)
    arr = arr[:, None] if arr.ndim == 1 else arr
    if arr.ndim != 2:
        raise ShapeError(f"{name} must be 1-D or 2-D, got shape {arr.shape}")
    return arr


def as_sequences(
    U: ArrayLike | Sequence[ArrayLike], Y: ArrayLike | Sequence[ArrayLike],
    groups: ArrayLike | None = None,
) -> Sequences:
    """Split time series into ``(u, y)`` sequences.

    Args:
        U: Inputs, shape ``(T, n_u)`` (or ``(T,)``), or a list of such arrays.
        Y: Outputs, shape ``(T, n_y)`` (or ``(T,)``), or a list matching ``U``.
        groups: For array inputs, an episode label per sample, shape ``(T,)``; every
            contiguous run of one label is a sequence. None means one sequence.

    Returns:
        List of ``(u, y)`` 2-D arrays with matching lengths.
    """
    if isinstance(U, list | tuple):
        if not isinstance(Y, list | tuple) or len(Y) != len(U) or groups is not None:
            raise ShapeError("with a list of U sequences pass a matching list of Y, no groups")
        pairs = [(_column(u, "U"), _column(y, "Y")) for u, y in zip(U, Y, strict=True)]
    else:
        u_all, y_all = _column(U, "U"), _column(Y, "Y")
        if groups is None:
            pairs = [(u_all, y_all)]
        else:
            labels = np.asarray(groups)
            if labels.shape != (u_all.shape[0],):
                raise ShapeError(f"groups must have shape ({u_all.shape[0]},), got {labels.shape}")
            cuts = np.flatnonzero(labels[1:] != labels[:-1]) + 1
            pairs = list(zip(np.split(u_all, cuts), np.split(y_all, cuts), strict=True))
    for u, y in pairs:
        if u.shape[0] != y.shape[0]:
            raise ShapeError(f"U has {u.shape[0]} samples but Y has {y.shape[0]}")
    return pairs


def lagged_features(
    u: FloatArray, y: FloatArray, input_delays: Sequence[int], feedback_delays: Sequence[int]
) -> tuple[FloatArray, FloatArray]:
    """Lagged regressors of ONE sequence.

    Args:
        u: Inputs, shape ``(T, n_u)``.
        y: Outputs, shape ``(T, n_y)``.
        input_delays: Delays of ``u`` [samples].
        feedback_delays: Delays of ``y`` [samples], all >= 1.

    Returns:
        ``(X, targets)`` with rows for ``t = d .. T-1`` (``d`` the largest delay):
        ``X[t - d] = [u(t - i) for i in input_delays] + [y(t - j) for j in feedback_delays]``
        and ``targets = y[d:]``. Empty if ``T <= d``.
    """
    d = max(max(input_delays), max(feedback_delays))
    n = max(u.shape[0] - d, 0)
    blocks = [u[d - i : d - i + n] for i in input_delays]
    blocks += [y[d - j : d - j + n] for j in feedback_delays]
    return np.hstack(blocks), y[d : d + n]


def stack_lagged(
    sequences: Sequences, input_delays: Sequence[int], feedback_delays: Sequence[int],
    respect_boundaries: bool = True,
) -> tuple[FloatArray, FloatArray]:
    """Lagged regressors of many sequences, stacked.

    Args:
        sequences: ``(u, y)`` pairs from :func:`as_sequences`.
        input_delays: Delays of ``u`` [samples].
        feedback_delays: Delays of ``y`` [samples].
        respect_boundaries: True builds lags within each sequence, so no row mixes two
            sequences. False first concatenates the sequences into one series, the naive
            approach the paper describes (§II-D): rows after each seam then mix the end of
            one sequence with the start of the next.

    Returns:
        ``(X, targets)`` stacked over sequences.
    """
    if not respect_boundaries:
        sequences = [(np.vstack([u for u, _ in sequences]), np.vstack([y for _, y in sequences]))]
    parts = [lagged_features(u, y, input_delays, feedback_delays) for u, y in sequences]
    return np.vstack([p[0] for p in parts]), np.vstack([p[1] for p in parts])
