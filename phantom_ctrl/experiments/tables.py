"""Markdown rows of per-joint NRMSE tables shared by the learning experiments."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["nrmse_header", "nrmse_row"]


def nrmse_header(keys: Sequence[str], n: int, extra: Sequence[str] = ()) -> str:
    """Header and separator: key columns, ``NRMSE j1 [%]`` … ``jn``, extra columns."""
    cols = [*keys, *(f"NRMSE j{i + 1} [%]" for i in range(n)), *extra]
    return "| " + " | ".join(cols) + " |\n" + "|---" * len(cols) + "|"


def nrmse_row(keys: Sequence[str], nrmse: np.ndarray, extra: Sequence[str] = ()) -> str:
    """One row: key cells, NRMSE per joint in percent (one decimal), extra cells."""
    vals = [f"{100 * x:.1f}" for x in nrmse]
    return "| " + " | ".join([*keys, *vals, *extra]) + " |"
