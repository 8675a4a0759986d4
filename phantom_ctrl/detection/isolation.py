"""Isolation: the link in contact from the pattern of τ̂_ext.

A force on link k produces torque only at joints 1..k (τ = J_kᵀ F, the columns of J_k past k
are zero), so the contact link is estimated as the last joint whose residual is significant
(Haddadin, De Luca and Albu-Schäffer, "Robot Collisions", T-RO 2017, Sec. IV).

The pattern is read over the *alarm episode* (:func:`alarm_episode`: from the alarm until
every joint is back under its threshold), at the sample where the normalised residual
max_i |r_i| / c_i peaks (``rule="at_peak"``, the default): there the contact torque Jᵀ F
dominates the estimate's error most. ``rule="any"`` takes instead each joint's peak over the
samples, which can combine a distal joint's transient cross-talk (the observer's coupling and
the inertia error times the contact's acceleration) from one instant with the contact pattern
of another.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from phantom_ctrl.errors import ConfigError, ShapeError

__all__ = ["isolate", "alarm_episode"]

Rule = Literal["at_peak", "any"]


def _check(r: np.ndarray, threshold: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    r = np.atleast_2d(np.asarray(r, dtype=float))
    c = np.asarray(threshold, dtype=float)
    if c.shape[-1] != r.shape[-1] or (c.ndim == 2 and c.shape[0] != r.shape[0]) or c.ndim > 2:
        raise ShapeError(f"residual has shape {r.shape}, thresholds {c.shape}: need (n,) or "
                         "one row per sample")
    if not (c > 0).all():
        raise ConfigError("isolation thresholds must be positive [N·m]")
    return r, np.broadcast_to(c, r.shape)


def isolate(r: np.ndarray, threshold: np.ndarray, rule: Rule = "at_peak") -> int:
    """The 1-based link in contact from residual samples r (T, n) or (n,) [N·m].

    ``threshold`` is (n,) or (T, n) [N·m]. With ``rule="at_peak"`` the significant joints
    are those over threshold at the sample of the largest normalised residual
    max_i |r_i| / c_i; with ``"any"``, those whose peak |r_i| over the samples exceeds c_i.
    The isolated link is the last significant joint (0 if none is).
    """
    r, c = _check(r, threshold)
    z = np.abs(r) / c
    if rule == "at_peak":
        sig = np.nonzero(z[int(np.argmax(z.max(axis=1)))] > 1.0)[0]
    elif rule == "any":
        sig = np.nonzero(z.max(axis=0) > 1.0)[0]
    else:
        raise ConfigError(f"isolation rule must be 'at_peak' or 'any', got {rule!r}")
    return int(sig[-1]) + 1 if sig.size else 0


def alarm_episode(r: np.ndarray, threshold: np.ndarray, start: int, max_len: int) -> slice:
    """The samples of the alarm episode that begins at index ``start`` of r (T, n) [N·m].

    From ``start`` up to (not including) the first later sample with every |r_i| ≤ c_i,
    at most ``max_len`` samples; at least the alarm sample itself.
    """
    r, c = _check(r, threshold)
    if not 0 <= start < r.shape[0] or max_len < 1:
        raise ShapeError(f"episode start {start} outside 0..{r.shape[0] - 1} or max_len < 1")
    end = min(r.shape[0], start + int(max_len))
    over = (np.abs(r[start:end]) > c[start:end]).any(axis=1)
    below = np.nonzero(~over[1:])[0]
    return slice(start, start + 1 + (int(below[0]) if below.size else end - start - 1))
