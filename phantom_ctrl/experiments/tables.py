"""Markdown rows of per-joint NRMSE tables shared by the learning experiments."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from phantom_ctrl.learning.separation import nrmse_cell, with_footnote

__all__ = ["nrmse_header", "nrmse_row", "nrmse_table"]


def nrmse_header(keys: Sequence[str], n: int, extra: Sequence[str] = ()) -> str:
    """Header and separator: key columns, ``NRMSE j1 [%]`` … ``jn``, extra columns."""
    cols = [*keys, *(f"NRMSE j{i + 1} [%]" for i in range(n)), *extra]
    return "| " + " | ".join(cols) + " |\n" + "|---" * len(cols) + "|"


def nrmse_row(keys: Sequence[str], nrmse: np.ndarray, extra: Sequence[str] = ()) -> str:
    """One row: key cells, NRMSE per joint [%] ("—" where no external torque acts), extras."""
    vals = [nrmse_cell(x) for x in nrmse]
    return "| " + " | ".join([*keys, *vals, *extra]) + " |"


def nrmse_table(rows: Sequence[str]) -> str:
    """The rows as one Markdown table, with the footnote when a "—" cell needs it."""
    return with_footnote("\n".join(rows))
