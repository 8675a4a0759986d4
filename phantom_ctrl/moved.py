"""Modules that moved into a subpackage, still importable from their package by the old name."""

from __future__ import annotations

import importlib
import warnings
from collections.abc import Callable
from typing import Any

__all__ = ["moved_modules"]


def moved_modules(package: str, moves: dict[str, str]) -> Callable[[str], Any]:
    """A package's ``__getattr__``: ``from package import name`` for a module that moved.

    ``moves`` maps a former module name to the subpackage (relative to ``package``) that holds
    it now; the module is imported from there, with a DeprecationWarning naming the new path.
    (``import package.name`` itself no longer resolves: the modules are internal.)
    """
    def __getattr__(name: str) -> Any:
        where = moves.get(name)
        if where is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        new = f"{package}.{where}.{name}"
        warnings.warn(f"{package}.{name} moved to {new}", DeprecationWarning, stacklevel=2)
        return importlib.import_module(new)
    return __getattr__
