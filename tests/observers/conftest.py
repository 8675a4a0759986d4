"""Fixtures for the observer tests: the synthetic plant of ``plant.py``."""

from __future__ import annotations

import importlib.util
import pathlib
import sys

import pytest

_spec = importlib.util.spec_from_file_location(
    "observer_test_plant", pathlib.Path(__file__).with_name("plant.py")
)
plant = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = plant
_spec.loader.exec_module(plant)


@pytest.fixture(scope="session")
def sim():
    """The plant module: ``Plant``, ``simulate`` (= ``observe`` of a ``run_plant``), ``zero``,
    ``N``, ``DT``, ``M0``."""
    return plant
