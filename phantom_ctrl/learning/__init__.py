"""Learned internal-dynamics models (paper §II-D, Fig. 1, Table I).

- :class:`BayesianMLPRegressor`: fNN with MATLAB ``trainbr`` (the paper's model).
- :class:`CascadeForwardRegressor`: the cNN (direct input-to-output weights).
- :class:`NARXRegressor`: NARX, trained open loop, run open or closed loop.
- :func:`make_fnn`, :func:`make_bayesian_fnn`: factories with the paper's settings.

Names are imported lazily, so ``import phantom_ctrl.learning`` does no work and a module that
is absent is only an error when its name is used.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from phantom_ctrl.learning.bayesian import BayesianMLPRegressor
    from phantom_ctrl.learning.cascade import CascadeForwardRegressor
    from phantom_ctrl.learning.dataset import Dataset
    from phantom_ctrl.learning.factory import ModelCfg, make_regressor
    from phantom_ctrl.learning.fnn import make_bayesian_fnn, make_fnn
    from phantom_ctrl.learning.narx import NARXRegressor
    from phantom_ctrl.learning.separation import (
        SeparationMetrics,
        attach_separation,
        separate,
        separation_metrics,
    )

_API = {
    "BayesianMLPRegressor": "phantom_ctrl.learning.bayesian",
    "CascadeForwardRegressor": "phantom_ctrl.learning.cascade",
    "NARXRegressor": "phantom_ctrl.learning.narx",
    "make_fnn": "phantom_ctrl.learning.fnn",
    "make_bayesian_fnn": "phantom_ctrl.learning.fnn",
    "Dataset": "phantom_ctrl.learning.dataset",
    "separate": "phantom_ctrl.learning.separation",
    "separation_metrics": "phantom_ctrl.learning.separation",
    "SeparationMetrics": "phantom_ctrl.learning.separation",
    "attach_separation": "phantom_ctrl.learning.separation",
    "ModelCfg": "phantom_ctrl.learning.factory",
    "make_regressor": "phantom_ctrl.learning.factory",
}

__all__ = [
    "Dataset",
    "ModelCfg",
    "SeparationMetrics",
    "attach_separation",
    "make_regressor",
    "separate",
    "separation_metrics",
    "BayesianMLPRegressor",
    "CascadeForwardRegressor",
    "NARXRegressor",
    "make_bayesian_fnn",
    "make_fnn",
]


def __getattr__(name: str) -> Any:
    if name in _API:
        return getattr(importlib.import_module(_API[name]), name)
    raise AttributeError(f"module 'phantom_ctrl.learning' has no attribute {name!r}")
