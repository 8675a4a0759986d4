"""Isolation: the link in contact from the pattern of τ̂_ext.

A force on link k produces torque only at joints 1..k (τ = J_kᵀ F, the columns of J_k past k
are zero), so the contact link is estimated as the last joint whose residual is significant
(Haddadin, De Luca and Albu-Schäffer, "Robot Collisions", T-RO 2017, Sec. IV).
"""

from __future__ import annotations

import numpy as np

from phantom_ctrl.errors import ShapeError

__all__ = ["isolate"]


def isolate(r: np.ndarray, threshold: np.ndarray) -> int:
    """The 1-based link in contact from residual samples r (T, n) or (n,) [N·m].

    A joint is significant if its peak |r_i| over the samples exceeds threshold_i; the
    isolated link is the last significant joint (0 if none is).
    """
    r = np.atleast_2d(np.asarray(r, dtype=float))
    c = np.asarray(threshold, dtype=float)
    if c.shape[-1] != r.shape[-1]:
        raise ShapeError(f"residual has {r.shape[-1]} joints, thresholds {c.shape[-1]}")
    peak = np.abs(r).max(axis=0)
    sig = np.nonzero(peak > (c if c.ndim == 1 else c.max(axis=0)))[0]
    return int(sig[-1]) + 1 if sig.size else 0
