"""An observer's gains from one number: its −3 dB bandwidth ω_b [rad/s].

``observers: [{name: ndob, params: {bandwidth: 95.8}}]`` gives each observer the gains whose
estimate follows τ_dist with that −3 dB bandwidth, on the robot at its start posture q0:

* ``ndob``: Y = ω_b M̂(q0), so L = Y M̂⁻¹ = ω_b I at q0 (Eq. (7)). On the PHANToM, with the
  paper's M̂ = 1e-3·I, ω_b = 95.8 rad/s gives Table I's Y = 0.0958·I N·m·s/rad exactly;
* ``gmo``: K_O = ω_b (the first-order filter's pole);
* ``eso``: ω = ω_b / √(√2 − 1) (the −3 dB frequency of (ω/(s + ω))² is 0.644 ω);
* ``eso_position``: ω = ω_b / √(2^{1/3} − 1) (of (ω/(s + ω))³: 0.510 ω);
* ``dkf``: ω = ω_b (the Butterworth pair's −3 dB frequency);
* ``smo``: (K1, K2) of :func:`~phantom_ctrl.observers.smo.linear_gains` at the class's damping
  ratio ξ = 6.

An NDOB without ``Y`` (nor ``bandwidth``) in a config gets :data:`DEFAULT_BANDWIDTH`, i.e.
Table I on the PHANToM and the same 95.8 rad/s on any other robot, whose M̂ is in kg·m², not
1e-3. The other observers' own defaults are bandwidths already (independent of M̂), matched to
95.8 rad/s, and are kept.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from phantom_ctrl.errors import ConfigError
from phantom_ctrl.observers.smo import SlidingModeMomentumObserver, linear_gains

__all__ = ["DEFAULT_BANDWIDTH", "BANDWIDTH_GAINS", "bandwidth_params", "observer_params"]

#: Table I's NDOB bandwidth: L = Y M̂⁻¹ = 0.0958 / 1e-3 = 95.8 s⁻¹ [rad/s].
DEFAULT_BANDWIDTH = 95.8


def _ndob(w: float, M0: np.ndarray) -> dict[str, Any]:
    return {"Y": w * M0}


def _smo(w: float, M0: np.ndarray) -> dict[str, Any]:
    K1, K2 = linear_gains(w, SlidingModeMomentumObserver.DEFAULT_DAMPING)
    return {"K1": K1, "K2": K2}


#: Per observer: the gains of a bandwidth ω_b [rad/s] at M̂(q0) (module docstring).
BANDWIDTH_GAINS: dict[str, Callable[[float, np.ndarray], dict[str, Any]]] = {
    "ndob": _ndob,
    "gmo": lambda w, M0: {"K_O": w},
    "eso": lambda w, M0: {"omega": w / np.sqrt(np.sqrt(2.0) - 1.0)},
    "eso_position": lambda w, M0: {"omega": w / np.sqrt(2.0 ** (1.0 / 3.0) - 1.0)},
    "dkf": lambda w, M0: {"omega": w},
    "smo": _smo,
}


def bandwidth_params(name: str, bandwidth: float, M0: np.ndarray) -> dict[str, Any]:
    """The gains of observer ``name`` for the −3 dB bandwidth ``bandwidth`` [rad/s].

    Args:
        name: Registry name of the observer.
        bandwidth: ω_b [rad/s], finite and > 0.
        M0: M̂ at the start posture (n, n) [kg·m²] (used by the NDOB).

    Raises:
        ConfigError: On an observer without a bandwidth form or a bad bandwidth.
    """
    if name not in BANDWIDTH_GAINS:
        raise ConfigError(f"params.bandwidth: observer {name!r} has no bandwidth form (one of "
                          f"{', '.join(BANDWIDTH_GAINS)}); give its gains")
    number = isinstance(bandwidth, (int, float)) and not isinstance(bandwidth, bool)
    w = float(bandwidth) if number else float("nan")
    if not (np.isfinite(w) and w > 0.0):
        raise ConfigError(f"params.bandwidth must be a number > 0 [rad/s], got {bandwidth!r}")
    return BANDWIDTH_GAINS[name](w, np.asarray(M0, dtype=float))


def _own_mass(params: dict[str, Any], n: int, M0: np.ndarray) -> np.ndarray:
    """The NDOB's own constant M̂ (``M_hat``) as (n, n), else the estimate's M̂(q0)."""
    given = params.get("M_hat")
    if given is None:
        return M0
    a = np.asarray(given, dtype=float)
    return a * np.eye(n) if a.ndim == 0 else (np.diag(a) if a.ndim == 1 else a)


def observer_params(name: str, params: dict[str, Any], n: int,
                    M0: np.ndarray | None) -> dict[str, Any]:
    """A config's observer params with ``bandwidth`` (or the NDOB's default) made gains.

    Args:
        name: Registry name of the observer.
        params: The config's params (not modified).
        n: Number of joints.
        M0: The estimate's M̂ at the start posture (n, n) [kg·m²]; None (no robot at hand):
            ``bandwidth`` is refused and an NDOB keeps its class default Y.

    Raises:
        ConfigError: ``bandwidth`` next to the gains it sets, or without M0.
    """
    out = dict(params)
    if "bandwidth" not in out and not (name == "ndob" and "Y" not in out and M0 is not None):
        return out
    bandwidth = out.pop("bandwidth", DEFAULT_BANDWIDTH)
    if M0 is None:
        raise ConfigError("params.bandwidth needs the robot's M̂ at its start posture; give "
                          "the observer's gains instead")
    gains = bandwidth_params(name, bandwidth, _own_mass(out, n, M0))
    clash = sorted(set(gains) & set(out))
    if clash:
        raise ConfigError(f"params: give either bandwidth or {', '.join(clash)}, not both")
    return {**out, **gains}
