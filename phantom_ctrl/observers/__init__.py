"""Disturbance observers: each estimates τ_dist of M̂ q̈ + Ŝ q̇ + ĝ = τ + τ_dist (docs/design.md §2).

Registered names: ``ndob`` (Eq. (7) of the paper), ``gmo``, ``eso``, ``eso_position``, ``dkf``,
``smo``.
Their defaults share the NDOB's −3 dB bandwidth of 95.8 rad/s.
"""

from .base import Observer, available_observers, make_observer, register
from .dkf import DisturbanceKalmanFilter
from .eso import ExtendedStateObserver, PositionExtendedStateObserver
from .gmo import GeneralizedMomentumObserver
from .ndob import NonlinearDisturbanceObserver
from .smo import SlidingModeMomentumObserver

__all__ = [
    "Observer",
    "available_observers",
    "make_observer",
    "register",
    "NonlinearDisturbanceObserver",
    "GeneralizedMomentumObserver",
    "ExtendedStateObserver",
    "PositionExtendedStateObserver",
    "DisturbanceKalmanFilter",
    "SlidingModeMomentumObserver",
]
