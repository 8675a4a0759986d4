"""The package's layout: the paper's figures apart from the studies, the command line in one
package, and every module that moved still importing by its former path."""

import importlib
import pickle
import sys
from pathlib import Path

import pytest

from phantom_ctrl.experiments.registry import EXPERIMENTS
from phantom_ctrl.moved import MOVED

PAPER = {"fig3_observers", "framework", "fig4_networks", "fig5_fig6_model_error",
         "learning_curve", "fig7_virtual_fixture"}


def test_every_experiment_lives_with_its_kind():
    for name, module in EXPERIMENTS.items():
        group = "paper" if name in PAPER else "studies"
        assert module == f"phantom_ctrl.experiments.{group}.{name}", name
        assert importlib.import_module(module).__name__ == module


def _forget(monkeypatch, old):
    """As in a new process: the former path neither imported nor set on its package."""
    monkeypatch.delitem(sys.modules, old, raising=False)
    parent, _, name = old.rpartition(".")
    monkeypatch.delattr(importlib.import_module(parent), name, raising=False)


@pytest.mark.parametrize("old", sorted(MOVED))
def test_a_moved_module_still_imports_by_its_former_name(monkeypatch, old):
    new = MOVED[old]
    _forget(monkeypatch, old)
    with pytest.warns(DeprecationWarning, match=f"{old} moved to {new}"):
        module = importlib.import_module(old)
    assert module is importlib.import_module(new)
    assert module.__name__ == module.__spec__.name == new  # the module keeps its own identity


def test_the_former_paths_in_each_form_of_import(monkeypatch):
    for old in ("phantom_ctrl.experiments.framework", "phantom_ctrl.sim.kernel",
                "phantom_ctrl.log"):
        _forget(monkeypatch, old)
    with pytest.warns(DeprecationWarning, match="moved to phantom_ctrl.experiments.paper"):
        from phantom_ctrl.experiments import framework
    assert framework is importlib.import_module("phantom_ctrl.experiments.paper.framework")
    with pytest.raises(ImportError):
        from phantom_ctrl.experiments import no_such_experiment  # noqa: F401
    with pytest.warns(DeprecationWarning, match="moved to phantom_ctrl.sim.core.kernel"):
        from phantom_ctrl.sim import kernel
    assert kernel is importlib.import_module("phantom_ctrl.sim.core.kernel")
    with pytest.warns(DeprecationWarning, match="phantom_ctrl.log moved to phantom_ctrl.io.log"):
        from phantom_ctrl.log import RunLog
    from phantom_ctrl.io.log import RunLog as now

    assert RunLog is now
    # a file pickled when the class lived at its former path loads as the class itself
    assert pickle.loads(b"cphantom_ctrl.log\nRunLog\n.") is now


def test_the_command_line_is_one_package():
    """Every subcommand's parser and main in phantom_ctrl/commands/, nowhere else."""
    import phantom_ctrl
    from phantom_ctrl.commands import SUBCOMMANDS

    for name, (target, _) in SUBCOMMANDS.items():
        assert target == f"phantom_ctrl.commands.{name}:main", name
    package = Path(phantom_ctrl.__file__).parent
    elsewhere = [str(p.relative_to(package)) for p in package.rglob("*.py")
                 if "argparse" in p.read_text() and p.parent.name != "commands"]
    assert elsewhere == []
