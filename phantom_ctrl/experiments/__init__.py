"""The experiments, by name (:mod:`~phantom_ctrl.experiments.registry`).

The paper's figures are in :mod:`phantom_ctrl.experiments.paper`, the studies beyond the paper
in :mod:`phantom_ctrl.experiments.studies`. A module's former path still imports as
``from phantom_ctrl.experiments import <name>`` (with a DeprecationWarning).
"""

from __future__ import annotations

import importlib
import warnings
from typing import Any

_PAPER = ("fig3_observers", "framework", "fig4_networks", "fig5_fig6_model_error",
          "learning_curve", "fig7_virtual_fixture", "step_metrics")
_STUDIES = ("hri_setpoint", "hri_figure", "sensing", "generalisation", "collision_detection",
            "collision_figures", "collision_reaction", "real_like_panda", "real_like_log",
            "real_like_report", "sample_log", "logger_stamps", "ls_check")


def __getattr__(name: str) -> Any:
    """A module of ``paper/`` or ``studies/`` by its name before they were split."""
    group = "paper" if name in _PAPER else "studies" if name in _STUDIES else None
    if group is None:
        raise AttributeError(f"module 'phantom_ctrl.experiments' has no attribute {name!r}")
    warnings.warn(f"phantom_ctrl.experiments.{name} moved to "
                  f"phantom_ctrl.experiments.{group}.{name}", DeprecationWarning, stacklevel=2)
    return importlib.import_module(f"phantom_ctrl.experiments.{group}.{name}")
