"""Test-session order: the modules marked ``slow`` first.

CI runs the suite on two workers, each test module whole on one (``--dist loadscope``). A
worker that picks a minutes-long module (the paper-scale framework, the notebooks) last runs
on alone while the other is idle; starting those first lets the short modules fill in beside
them. Within a module the order is unchanged.
"""

from __future__ import annotations


def pytest_collection_modifyitems(session, config, items):
    slow = {item.module.__name__ for item in items
            if item.get_closest_marker("slow") is not None and item.module is not None}
    items.sort(key=lambda item: 0 if item.module is not None and item.module.__name__ in slow
               else 1)
