"""Test-session order: the modules marked ``slow`` first.

CI runs the suite on two workers, each test module whole on one (``--dist loadscope``). A
worker that picks a minutes-long module (the paper-scale framework, the notebooks) last runs
on alone while the other is idle; starting those first lets the short modules fill in beside
them. Within a module the order is unchanged.
"""

from __future__ import annotations

import importlib.util
import pathlib
import sys

import pytest


def pytest_collection_modifyitems(session, config, items):
    slow = {item.module.__name__ for item in items
            if item.get_closest_marker("slow") is not None and item.module is not None}
    items.sort(key=lambda item: 0 if item.module is not None and item.module.__name__ in slow
               else 1)


_spec = importlib.util.spec_from_file_location(
    "phantom_ctrl_test_urdfs", pathlib.Path(__file__).with_name("urdf_builder.py"))
_urdfs = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = _urdfs
_spec.loader.exec_module(_urdfs)


@pytest.fixture(scope="session")
def urdfs():
    """The URDF writer of ``urdf_builder.py``: ``link``, ``joint``, ``robot``, ...."""
    return _urdfs


@pytest.fixture(scope="session")
def mobile_manipulator_urdf(tmp_path_factory) -> str:
    """Path of the TIAGo-like mobile manipulator's URDF (``urdf_builder.mobile_manipulator``)."""
    path = tmp_path_factory.mktemp("mobile_manipulator") / "mobile_manipulator.urdf"
    path.write_text(_urdfs.mobile_manipulator())
    return str(path)


def pytest_terminal_summary(terminalreporter):
    """How many code blocks of the README and docs/ ran (tests/test_doc_snippets.py), and
    which did not, each with its page's reason."""
    def blocks(category):
        return [r for r in terminalreporter.stats.get(category, [])
                if "test_doc_snippets.py::test_block[" in getattr(r, "nodeid", "")]

    ran, failed, skipped = blocks("passed"), blocks("failed"), blocks("skipped")
    if not (ran or failed or skipped):
        return
    terminalreporter.section("code blocks of README.md and docs/")
    terminalreporter.line(f"{len(ran)} run, {len(failed)} failed, {len(skipped)} not run")
    for r in skipped:
        reason = r.longrepr[2] if isinstance(r.longrepr, tuple) else str(r.longrepr)
        terminalreporter.line(f"  {reason.removeprefix('Skipped: ')}")
