"""Modules that moved: their former paths still import, with a DeprecationWarning.

:data:`MOVED` maps a former module path to the module that holds its code now. Both
``import phantom_ctrl.log`` and ``from phantom_ctrl import log`` (and ``from phantom_ctrl.log
import read_log``) give the new module itself — the same object, so its classes and functions
are the ones the package uses, and a file pickled under a former path still loads. The finder
is installed when :mod:`phantom_ctrl` is imported; it answers for the names of :data:`MOVED`
only.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import sys
import warnings
from types import ModuleType
from typing import Any

__all__ = ["MOVED", "install"]

_EXPERIMENTS = "phantom_ctrl.experiments"
_PAPER = ("fig3_observers", "framework", "fig4_networks", "fig5_fig6_model_error",
          "learning_curve", "fig7_virtual_fixture", "step_metrics")
_STUDIES = ("hri_setpoint", "hri_figure", "sensing", "generalisation", "collision_detection",
            "collision_figures", "collision_reaction", "real_like_panda", "real_like_log",
            "real_like_report", "sample_log", "logger_stamps", "ls_check")
_CORE = ("kernel", "kernel_observers", "plant_step", "lowering", "compiled")

#: former module path → its module now.
MOVED: dict[str, str] = {
    **{f"{_EXPERIMENTS}.{m}": f"{_EXPERIMENTS}.paper.{m}" for m in _PAPER},
    **{f"{_EXPERIMENTS}.{m}": f"{_EXPERIMENTS}.studies.{m}" for m in _STUDIES},
    **{f"phantom_ctrl.sim.{m}": f"phantom_ctrl.sim.core.{m}" for m in _CORE},
    # reading and writing files: phantom_ctrl.io
    "phantom_ctrl.log": "phantom_ctrl.io.log",
    "phantom_ctrl.sim.output": "phantom_ctrl.io.output",
    "phantom_ctrl.learn.logs": "phantom_ctrl.io.robot_logs",
    "phantom_ctrl.learn.writers": "phantom_ctrl.io.writers",
    # the command line: phantom_ctrl.commands
    "phantom_ctrl.command": "phantom_ctrl.commands",
    "phantom_ctrl.cli_errors": "phantom_ctrl.commands.errors",
    "phantom_ctrl.cli": "phantom_ctrl.commands.sim",
    "phantom_ctrl.sim.cli": "phantom_ctrl.commands.sim",
    "phantom_ctrl.learn.cli": "phantom_ctrl.commands.learn",
    "phantom_ctrl.export.cli": "phantom_ctrl.commands.export",
    "phantom_ctrl.viz.cli": "phantom_ctrl.commands.viz",
}


class _Alias(importlib.abc.Loader):
    """Loads a former path as the module that holds it now."""

    def __init__(self, new: str):
        self.new = new
        self.spec: importlib.machinery.ModuleSpec | None = None

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType:
        # stacklevel 2: the importing line (warnings skips the import system's frames)
        warnings.warn(f"{spec.name} moved to {self.new}", DeprecationWarning, stacklevel=2)
        module = importlib.import_module(self.new)
        self.spec = module.__spec__
        return module

    def exec_module(self, module: ModuleType) -> None:
        # the module ran when it was imported under its own name; the import system set its
        # __spec__ to the former path's: give it back its own
        module.__spec__ = self.spec


class _MovedFinder(importlib.abc.MetaPathFinder):
    def find_spec(self, fullname: str, path: Any = None,
                  target: Any = None) -> importlib.machinery.ModuleSpec | None:
        new = MOVED.get(fullname)
        return None if new is None else importlib.machinery.ModuleSpec(fullname, _Alias(new))


def install() -> None:
    """Put the finder first on ``sys.meta_path`` (once)."""
    if not any(isinstance(f, _MovedFinder) for f in sys.meta_path):
        sys.meta_path.insert(0, _MovedFinder())
