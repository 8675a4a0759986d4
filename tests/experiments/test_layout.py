"""The experiments' layout: the paper's figures apart from the studies beyond the paper."""

import importlib

import pytest

from phantom_ctrl.experiments.registry import EXPERIMENTS

PAPER = {"fig3_observers", "framework", "fig4_networks", "fig5_fig6_model_error",
         "learning_curve", "fig7_virtual_fixture"}


def test_every_experiment_lives_with_its_kind():
    for name, module in EXPERIMENTS.items():
        group = "paper" if name in PAPER else "studies"
        assert module == f"phantom_ctrl.experiments.{group}.{name}", name
        assert importlib.import_module(module).__name__ == module


def test_a_moved_module_still_imports_by_its_former_name():
    with pytest.warns(DeprecationWarning, match="moved to phantom_ctrl.experiments.paper"):
        from phantom_ctrl.experiments import framework
    assert framework is importlib.import_module("phantom_ctrl.experiments.paper.framework")
    with pytest.raises(ImportError):
        from phantom_ctrl.experiments import no_such_experiment  # noqa: F401
    # the compiled core's modules likewise
    with pytest.warns(DeprecationWarning, match="moved to phantom_ctrl.sim.core.kernel"):
        from phantom_ctrl.sim import kernel
    assert kernel is importlib.import_module("phantom_ctrl.sim.core.kernel")
