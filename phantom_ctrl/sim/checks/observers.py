"""Every observer's discretisation at sim.dt and the estimate's M̂ at the start posture.

The checks the compiled loop's lowering makes, for either engine (a gain unstable at the
control period is a GainError before any period runs): the explicit NDOB needs every
eigenvalue of h·L = h·Y M̂⁻¹ inside (0, 2), the GMO's form A K_O·h < 2, the SMO's linear part
h·K2 < K1 < 2/h + h·K2/2. The implicit NDOB, the GMO's form B, the ESOs and the DKF are stable
for any gain. The finding's ratio is the factor to that limit.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from phantom_ctrl.errors import GainError
from phantom_ctrl.sim.checks.report import Finding

__all__ = ["observer_findings"]


def _ratio(observer: Any, A0: np.ndarray, dt: float) -> tuple[float, str]:
    """(factor to the stability limit, what was measured) of one observer."""
    from phantom_ctrl.observers.gmo import GeneralizedMomentumObserver
    from phantom_ctrl.observers.ndob import NonlinearDisturbanceObserver
    from phantom_ctrl.observers.smo import SlidingModeMomentumObserver

    if isinstance(observer, NonlinearDisturbanceObserver) and observer.method == "explicit":
        A = A0 if observer.M_hat is None else np.linalg.inv(observer.M_hat)[None]
        top = float(np.max(np.abs(np.linalg.eigvals(dt * (observer.Y @ A)))))
        return 2.0 / top, f"max |L|·dt = {top:.3g} (needs < 2)"
    if isinstance(observer, GeneralizedMomentumObserver) and observer.form == "A":
        top = float(np.max(observer.K_O) * dt)
        return 2.0 / top, f"K_O·dt = {top:.3g} (needs < 2)"
    if isinstance(observer, SlidingModeMomentumObserver):
        k1, k2 = observer.K1, observer.K2
        ratio = float(np.min(np.minimum(k1 / (dt * k2), (2.0 / dt + dt * k2 / 2.0) / k1)))
        return ratio, f"K1 within (dt·K2, 2/dt + dt·K2/2) by ×{ratio:.3g}"
    return float("inf"), "stable for any gain"


def observer_findings(sim: Any, M0: np.ndarray) -> list[Finding]:
    """A finding per observer with a compiled form, at M̂(q0) (B, n, n) [kg·m²].

    Raises:
        GainError: An observer unstable at sim.dt, named (``observers: <name>: ...``).
    """
    compiled = [(name, o) for name, o in sim.observers.items()
                if hasattr(o, "compiled_parameters")]
    if not compiled:
        return []
    A0, dt = np.linalg.inv(M0), sim.settings.dt
    out = []
    for name, o in compiled:
        try:
            o.compiled_parameters(A0, M0, sim.estimate.M_hat is not None, dt)
        except GainError as exc:
            raise GainError(f"observers: {name}: {exc}") from None
        ratio, what = _ratio(o, A0, dt)
        out.append(Finding(f"observer {name}", "ok", ratio, f"{name}: {what} at sim.dt = {dt:g} s"))
    return out
