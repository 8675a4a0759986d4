"""Cost of one observer update [µs] at B = 1 and B = 38, n = 3 (prints figures, not a test)."""

from __future__ import annotations

import time

import numpy as np

from phantom_ctrl.model.terms import DynamicsTerms, State
from phantom_ctrl.observers import available_observers, make_observer

N, DT, REPS = 3, 1e-3, 2000


def _terms(B: int, rng: np.random.Generator, M: np.ndarray) -> DynamicsTerms:
    z3 = np.zeros((B, 3))
    return DynamicsTerms(
        M=M,
        Cv=rng.normal(size=(B, N)) * 1e-3,
        g=rng.normal(size=(B, N)) * 0.05,
        J=np.zeros((B, 3, N)),
        Jdot_v=z3,
        x=z3,
        xdot=z3,
    )


def bench(name: str, B: int, constant_M: bool) -> float:
    """Mean wall time of one update [µs] over REPS − 1 updates after a first, untimed one."""
    rng = np.random.default_rng(0)
    M = np.broadcast_to(1e-3 * np.eye(N), (B, N, N)).copy()
    obs = make_observer(name, N)
    q = rng.normal(size=(B, N))
    obs.reset(State(0.0, q, q), _terms(B, rng, M))
    inputs = []
    for k in range(REPS):
        Mk = M if constant_M else M * (1.0 + 0.1 * np.sin(1e-3 * k))
        q = rng.normal(size=(B, N))
        inputs.append((State(k * DT, q, q), q * 1e-3, _terms(B, rng, Mk)))
    obs.update(*inputs[0], DT)  # first call: loads (or compiles) the step, not timed
    t0 = time.perf_counter()
    for state, tau, terms in inputs[1:]:
        obs.update(state, tau, terms, DT)
    return (time.perf_counter() - t0) / (REPS - 1) * 1e6


def main() -> None:
    print(f"{'observer':14s} {'B=1':>8s} {'B=38':>8s} {'B=38, M̂(q)':>12s}   [µs per update]")
    for name in available_observers():
        print(
            f"{name:14s} {bench(name, 1, True):8.1f} {bench(name, 38, True):8.1f} "
            f"{bench(name, 38, False):12.1f}"
        )


if __name__ == "__main__":
    main()
