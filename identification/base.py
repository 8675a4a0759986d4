"""Base parameters by QR with column pivoting (Gautier 1990; docs/algorithms.md §7).

On a stack W of regressors at random states, ``W P = Q R`` with column pivoting; the rank b is
the number of |R_jj| > tol·|R_11|. With P = [P1 P2] and R = [[R1, R2], [0, ≈0]], the base
parameters are β = π1 + R1⁻¹ R2 π2 = K_b π and the base regressor is W_b = W P1, so that
W π = W_b β for every π.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from identification.regressor import Regressor
from phantom_ctrl.errors import ConfigError
from phantom_ctrl.model.terms import readonly

__all__ = ["BaseParameters", "base_parameters", "random_states"]


@dataclass(frozen=True)
class BaseParameters:
    """The base-parameter definition of a regressor.

    Attributes:
        independent: Indices of the b standard parameters kept as pivots (columns of W_b).
        K_b: Map from standard to base parameters, β = K_b π, shape (b, p).
        n_inertial: Rank of the inertial (+ armature) columns alone.
        names: Readable combination of each base parameter.
        units: Unit of each base parameter (that of its pivot).
    """

    independent: np.ndarray
    K_b: np.ndarray
    n_inertial: int
    names: tuple[str, ...]
    units: tuple[str, ...]

    @property
    def count(self) -> int:
        """Number of base parameters b."""
        return int(self.independent.size)

    def project(self, W: np.ndarray) -> np.ndarray:
        """Base regressor W_b from a full regressor (..., p) → (..., b)."""
        return W[..., self.independent]

    def from_standard(self, pi: np.ndarray) -> np.ndarray:
        """β = K_b π."""
        return self.K_b @ np.asarray(pi, dtype=float)


def random_states(
    regressor: Regressor, n_samples: int, seed: int, v_scale: float = 2.0, a_scale: float = 5.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Random (θ, θ̇, θ̈) within the joint range (±π where unlimited), shapes (K, n)."""
    rng = np.random.default_rng(seed)
    robot = regressor.robot
    lo = np.where(np.isfinite(robot.q_lower), robot.q_lower, -np.pi)
    hi = np.where(np.isfinite(robot.q_upper), robot.q_upper, np.pi)
    n = robot.nv
    q = rng.uniform(lo, hi, (n_samples, n))
    v = rng.uniform(-v_scale, v_scale, (n_samples, n))
    a = rng.uniform(-a_scale, a_scale, (n_samples, n))
    return q, v, a


def _rank(R: np.ndarray, tol: float) -> int:
    diag = np.abs(np.diag(R))
    return int(np.sum(diag > tol * diag[0])) if diag.size and diag[0] > 0 else 0


def _describe(K_b: np.ndarray, independent: np.ndarray, names: tuple[str, ...]) -> list[str]:
    out = []
    for row, j in zip(K_b, independent, strict=True):
        terms = [names[j]]
        for k in np.flatnonzero(row):
            if k != j:
                terms.append(f"{row[k]:+.4g}·{names[k]}")
        out.append(" ".join(terms))
    return out


def base_parameters(
    regressor: Regressor, n_samples: int = 300, seed: int = 0, tol: float = 1e-8
) -> BaseParameters:
    """Base parameters of a regressor, from QR with column pivoting on random states.

    Args:
        regressor: The regressor.
        n_samples: Number of random states K (rows K·n).
        seed: Seed of the random states.
        tol: Relative rank tolerance on |R_jj| / |R_11|.

    Returns:
        The base-parameter definition; its count is the numerical rank (never hard-coded).

    Raises:
        ConfigError: On too few samples for the number of parameters.
    """
    p, n = regressor.n_params, regressor.nv
    if n_samples * n < p:
        raise ConfigError(f"base.n_samples = {n_samples} gives {n_samples * n} rows < p = {p}")
    W = regressor.matrix(*random_states(regressor, n_samples, seed)).reshape(-1, p)
    _, R, perm = sla.qr(W, mode="economic", pivoting=True)
    b = _rank(R, tol)
    R1, R2 = R[:b, :b], R[:b, b:]
    K_b = np.zeros((b, p))
    K_b[:, perm[:b]] = np.eye(b)
    coef = sla.solve_triangular(R1, R2)
    coef[np.abs(coef) < 1e-10] = 0.0
    K_b[:, perm[b:]] = coef
    order = np.argsort(perm[:b])  # base parameters in standard-parameter order
    independent, K_b = perm[:b][order], K_b[order]
    ni = regressor.n_inertial
    _, Ri, _ = sla.qr(W[:, :ni], mode="economic", pivoting=True) if ni else (None, np.zeros(0), 0)
    units = regressor.units
    return BaseParameters(
        independent=readonly(np.array(independent)),
        K_b=readonly(K_b),
        n_inertial=_rank(np.atleast_2d(Ri), tol) if ni else 0,
        names=tuple(_describe(K_b, independent, regressor.names)),
        units=tuple(units[j] for j in independent),
    )
