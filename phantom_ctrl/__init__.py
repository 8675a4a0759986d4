"""phantom_ctrl: impedance control with disturbance observers and learned internal dynamics.

The top level is a short, curated API; everything else lives in the subpackages
(``model``, ``trajectories``, ``disturbances``, ``controllers``, ``observers``, ``learning``,
``sim``, ``experiments``, ``viz``). Names are resolved lazily so importing the package does no work.
"""

from __future__ import annotations

import importlib
from typing import Any

from phantom_ctrl import moved as _moved

_moved.install()  # a module's former path still imports (phantom_ctrl.moved.MOVED)

__version__ = "0.1.0"

_API = {
    "load_phantom": "phantom_ctrl.model.loading",
    "load_robot": "phantom_ctrl.model.loading",
    "RobotModel": "phantom_ctrl.model.robot",
    "DynamicsTerms": "phantom_ctrl.model.terms",
    "State": "phantom_ctrl.model.terms",
    "simulate": "phantom_ctrl.sim.run",
    "load_config": "phantom_ctrl.sim.config",
    "RunLog": "phantom_ctrl.io.log",
    "read_log": "phantom_ctrl.io.log",
    "PhantomCtrlError": "phantom_ctrl.errors",
    "ConfigError": "phantom_ctrl.errors",
    "ModelError": "phantom_ctrl.errors",
    "FrameNotFound": "phantom_ctrl.errors",
    "DivergenceError": "phantom_ctrl.errors",
}

__all__ = sorted(_API) + ["__version__"]


def __getattr__(name: str) -> Any:
    if name in _API:
        return getattr(importlib.import_module(_API[name]), name)
    raise AttributeError(f"module 'phantom_ctrl' has no attribute {name!r}")
