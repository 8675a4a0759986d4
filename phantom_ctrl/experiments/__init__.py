"""The experiments, by name (:mod:`~phantom_ctrl.experiments.registry`).

The paper's figures are in :mod:`phantom_ctrl.experiments.paper`, the studies beyond the paper
in :mod:`phantom_ctrl.experiments.studies`. A module's former path still imports as
``from phantom_ctrl.experiments import <name>`` (with a DeprecationWarning).
"""

from phantom_ctrl.moved import moved_modules

_PAPER = ("fig3_observers", "framework", "fig4_networks", "fig5_fig6_model_error",
          "learning_curve", "fig7_virtual_fixture", "step_metrics")
_STUDIES = ("hri_setpoint", "hri_figure", "sensing", "generalisation", "collision_detection",
            "collision_figures", "collision_reaction", "real_like_panda", "real_like_log",
            "real_like_report", "sample_log", "logger_stamps", "ls_check")

_MOVES = dict.fromkeys(_PAPER, "paper") | dict.fromkeys(_STUDIES, "studies")
__getattr__ = moved_modules(__name__, _MOVES)
