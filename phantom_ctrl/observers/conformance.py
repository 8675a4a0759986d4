"""Runtime checks that keep every observer inside the Observer protocol (base.py).

Shapes are validated in full at ``reset`` and by cheap shape comparisons on every ``update``;
outputs are handed out as read-only copies so that callers cannot reach internal state.
"""

from __future__ import annotations

import numpy as np

from phantom_ctrl.errors import ConfigError, ShapeError
from phantom_ctrl.model.terms import DynamicsTerms, State, as_batch

__all__ = ["check_reset", "check_update", "frozen", "matvec"]


def check_reset(state0: State, terms0: DynamicsTerms, n: int) -> int:
    """Validate the state and terms handed to ``reset`` and return the batch size B.

    Raises:
        ShapeError: If q, v, Cv, g or M do not have the shapes (B, n) / (B, n, n).
    """
    q = as_batch(state0.q, n, "state0.q")
    batch = q.shape[0]
    for arr, name in ((state0.v, "state0.v"), (terms0.Cv, "terms0.Cv"), (terms0.g, "terms0.g")):
        if as_batch(arr, n, name).shape[0] != batch:
            raise ShapeError(f"{name} must have shape ({batch}, {n}), got {np.shape(arr)}")
    if np.shape(terms0.M) != (batch, n, n) or not np.all(np.isfinite(terms0.M)):
        raise ShapeError(f"terms0.M must be finite with shape ({batch}, {n}, {n})")
    return batch


def check_update(
    state: State, tau: np.ndarray, terms: DynamicsTerms, dt: float, batch: int | None
) -> np.ndarray:
    """Cheap per-step check of ``update``'s arguments; returns ``tau`` as a float array.

    Raises:
        ConfigError: If ``reset`` was not called or ``dt`` is not positive.
        ShapeError: If an argument's shape does not match the batch fixed at ``reset``.
    """
    if batch is None:
        raise ConfigError("observer.update() called before reset()")
    if not dt > 0.0:
        raise ConfigError(f"dt must be > 0 [s], got {dt}")
    tau = np.asarray(tau, dtype=float)
    shape = state.q.shape
    if (
        tau.shape != shape
        or shape[0] != batch
        or state.v.shape != shape
        or terms.Cv.shape != shape
        or terms.g.shape != shape
        or terms.M.shape != shape + shape[1:]
    ):
        raise ShapeError(
            f"update expects q, v, tau, Cv, g of shape ({batch}, n) and M of shape "
            f"({batch}, n, n); got q {shape}, tau {tau.shape}, M {terms.M.shape}"
        )
    return tau


def frozen(a: np.ndarray) -> np.ndarray:
    """Return a read-only copy of ``a`` (the observer keeps no reference to it)."""
    out = np.array(a, dtype=float, copy=True)
    out.setflags(write=False)
    return out


def matvec(A: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Batched matrix-vector product: A (n, n) or (B, n, n) times x (B, n) -> (B, n)."""
    if A.ndim == 2:
        return x @ A.T
    return (A @ x[..., None])[..., 0]
