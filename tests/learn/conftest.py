"""Writing simulated runs as the logs a real robot leaves: ROS 2 bags and CSV files."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from phantom_ctrl.io.writers import write_bag, write_csv


@pytest.fixture(scope="session")
def logio():
    """Helpers: ``write_bag``, ``write_csv``."""
    return SimpleNamespace(write_bag=write_bag, write_csv=write_csv)
