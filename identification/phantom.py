"""The PHANToM's 8 closed-form base combinations (docs/phantom-model.md §4.3), read off a model.

M11 = A0 + A2 cos 2θ2 + A3 cos 2θ3 + K cos θ2 sin θ3,   M23 = −(K/2) sin(θ2 − θ3),
M22, M33 constant,   g2 = kg2 cos θ2,   g3 = kg3 sin θ3.
"""

from __future__ import annotations

import numpy as np

from phantom_ctrl.model.robot import RobotModel

__all__ = ["CAVUSOGLU", "PHANTOM_UNITS", "phantom_combinations"]

#: Values of §4.3 with Cavusoglu's parameters (g = 9.81).
CAVUSOGLU = {
    "A0": 2.8328e-3,
    "A2": 1.1319e-3,
    "A3": -3.9120e-4,
    "K": 9.1230e-4,
    "M22": 2.4264e-3,
    "M33": 9.3189e-4,
    "kg2": -0.01630,
    "kg3": -0.07376,
}
PHANTOM_UNITS = {k: "kg·m²" for k in ("A0", "A2", "A3", "K", "M22", "M33")} | {
    "kg2": "N·m",
    "kg3": "N·m",
}


def phantom_combinations(robot: RobotModel, n_configs: int = 50, seed: int = 0) -> dict[str, float]:
    """Least-squares fit of the 8 combinations to M(θ) and g(θ) of a 3-joint PHANToM model.

    Args:
        robot: A PHANToM model (true or identified).
        n_configs: Random configurations θ ∈ [−π, π]³ used for the fit.
        seed: Seed of the configurations.
    """
    th = np.random.default_rng(seed).uniform(-np.pi, np.pi, (n_configs, 3))
    M, g = robot.mass_matrix(th), robot.gravity(th)
    t2, t3 = th[:, 1], th[:, 2]
    one, zero = np.ones_like(t2), np.zeros_like(t2)
    rows11 = np.column_stack([one, np.cos(2 * t2), np.cos(2 * t3), np.cos(t2) * np.sin(t3)])
    rows23 = np.column_stack([zero, zero, zero, -0.5 * np.sin(t2 - t3)])
    A = np.vstack([rows11, rows23])
    A0, A2, A3, K = np.linalg.lstsq(A, np.concatenate([M[:, 0, 0], M[:, 1, 2]]), rcond=None)[0]
    kg2 = np.linalg.lstsq(np.cos(t2)[:, None], g[:, 1], rcond=None)[0][0]
    kg3 = np.linalg.lstsq(np.sin(t3)[:, None], g[:, 2], rcond=None)[0][0]
    return {
        "A0": float(A0),
        "A2": float(A2),
        "A3": float(A3),
        "K": float(K),
        "M22": float(M[:, 1, 1].mean()),
        "M33": float(M[:, 2, 2].mean()),
        "kg2": float(kg2),
        "kg3": float(kg3),
    }
