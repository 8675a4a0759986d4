"""Sweeps: many configs in parallel (joblib locally, or Dask), one table of metrics.

``spec`` expands a sweep config into runs, ``run`` executes one, ``store`` keeps the records
and the table, ``core`` schedules them and is the CLI (``python -m phantom_ctrl.sweep``).
"""

from phantom_ctrl.sweep.core import TABLE_NAME, SweepResult, main, run_sweep, summary

__all__ = ["TABLE_NAME", "SweepResult", "main", "run_sweep", "summary"]
