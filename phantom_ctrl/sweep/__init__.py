"""Sweeps: many configs in parallel (joblib locally, or Dask), one table of metrics.

``spec`` expands a sweep config into runs, ``run`` executes one, ``store`` keeps the records
and the table, ``core`` schedules them; the command, ``python -m phantom_ctrl.sweep``, is
:mod:`phantom_ctrl.commands.sweep`.
"""

from typing import Any

from phantom_ctrl.sweep.core import TABLE_NAME, SweepResult, run_sweep, summary

__all__ = ["TABLE_NAME", "SweepResult", "main", "run_sweep", "summary"]


def __getattr__(name: str) -> Any:
    if name == "main":  # the command's entry point (its module imports this package)
        from phantom_ctrl.commands.sweep import main

        return main
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
