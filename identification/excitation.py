"""Optimal excitation: Fourier-series trajectories minimising cond(W_b) (docs/algorithms.md §6).

Each candidate is built from raw coefficients x ∈ [−1, 1]^(2·n·N) that are made feasible *by
construction*: the rest-to-rest projection (Σ_l a_l = 0, Σ_l l·b_l = 0), the exact per-joint
scaling of :meth:`ExcitingTrajectory.random` (|θ − θ0| ≤ s·Δθ_max, |θ̇| ≤ s·θ̇_max,
|θ̈| ≤ s·θ̈_max), then one common shrink so that every *tree* joint q_tree = Gθ stays inside its
own limits on the sampling grid (the PHANToM's relative elbow limits). The criterion is
``"cond"``: log cond of the column-normalised base regressor sampled over one period, or
``"logdet"``: −log det(W̄ᵀW̄) of the column-normalised regressor (d-optimality on the
normalised columns). Random draws are scored, the best ``n_restarts`` refined with L-BFGS-B.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.optimize import minimize

from identification.base import BaseParameters
from identification.estimation import condition_number
from identification.regressor import Regressor
from phantom_ctrl.errors import ConfigError
from phantom_ctrl.model.terms import readonly
from phantom_ctrl.trajectories import ExcitingTrajectory

__all__ = ["ExcitationDesign", "ExcitationProblem", "design_excitation"]


@dataclass(frozen=True)
class ExcitationDesign:
    """An optimised exciting trajectory and how it compares with random ones.

    Attributes:
        trajectory: The optimised trajectory (one run).
        condition_number: cond of its column-normalised base regressor over one period.
        random_condition_numbers: cond of each random draw, shape (n_random,).
        criterion: ``"cond"`` or ``"logdet"``.
    """

    trajectory: ExcitingTrajectory
    condition_number: float
    random_condition_numbers: np.ndarray
    criterion: str

    @property
    def random_median(self) -> float:
        """Median condition number of the random trajectories."""
        return float(np.median(self.random_condition_numbers))


class ExcitationProblem:
    """Feasible-by-construction Fourier trajectories and their excitation criterion.

    Args:
        regressor: The regressor.
        base: The base-parameter definition.
        v_max: Velocity limit, scalar or (n,) [rad/s].
        a_max: Acceleration limit, scalar or (n,) [rad/s²].
        n_harmonics: Harmonics N per joint.
        base_frequency: f_f [Hz]; the period 1/f_f is sampled at ``n_samples`` points.
        margin: Distance kept from every (actuated and tree) joint limit [rad].
        q_center: Centre θ0 (n,) [rad]; default the least-squares fit of G θ0 to the tree
            mid-ranges, clipped into the actuated range.
        n_samples: Samples per period for the criterion.
        criterion: ``"cond"`` or ``"logdet"``.
        safety: Fraction of each limit that is used, in (0, 1].
    """

    def __init__(
        self,
        regressor: Regressor,
        base: BaseParameters,
        v_max: float | np.ndarray,
        a_max: float | np.ndarray,
        n_harmonics: int = 5,
        base_frequency: float = 0.2,
        margin: float = 0.1,
        q_center: np.ndarray | None = None,
        n_samples: int = 100,
        criterion: Literal["cond", "logdet"] = "cond",
        safety: float = 0.95,
    ):
        if criterion not in ("cond", "logdet"):
            raise ConfigError(f"criterion must be 'cond' or 'logdet', got {criterion!r}")
        if n_harmonics < 2 or n_samples < 3:
            raise ConfigError("need n_harmonics >= 2 and n_samples >= 3")
        self.regressor, self.base, self.criterion = regressor, base, criterion
        robot = regressor.robot
        n = robot.nv
        self.n, self.N, self.f = n, int(n_harmonics), float(base_frequency)
        self._wl = 2 * np.pi * self.f * np.arange(1, self.N + 1)
        self._t = np.arange(n_samples) / (n_samples * self.f)
        self._v, self._a = np.broadcast_to(v_max, (n,)), np.broadcast_to(a_max, (n,))
        self._safety = float(safety)
        m = robot.pin_model
        self._G = np.array(robot.G)
        self._tlo, self._thi = self._tree_limits(m, margin)
        self.q_center = self._center(robot, q_center, margin)
        self._dq = np.minimum(robot.q_upper - self.q_center, self.q_center - robot.q_lower)
        self._dq = np.where(np.isfinite(self._dq), self._dq - margin, np.pi)
        if np.any(self._dq <= 0):
            raise ConfigError("q_center must lie inside the joint range by more than the margin")

    def _tree_limits(self, m, margin: float) -> tuple[np.ndarray, np.ndarray]:
        lo, hi = np.full(m.nv, -np.inf), np.full(m.nv, np.inf)
        for j in range(1, m.njoints):
            jm = m.joints[j]
            if jm.nq == 1:
                lo[jm.idx_v] = m.lowerPositionLimit[jm.idx_q] + margin
                hi[jm.idx_v] = m.upperPositionLimit[jm.idx_q] - margin
        return lo, hi

    def _center(self, robot, q_center, margin: float) -> np.ndarray:
        if q_center is not None:
            return np.asarray(q_center, dtype=float).reshape(robot.nv)
        mid = np.where(np.isfinite(self._tlo + self._thi), 0.5 * (self._tlo + self._thi), 0.0)
        c = np.linalg.lstsq(self._G, mid, rcond=None)[0]
        lo = np.where(np.isfinite(robot.q_lower), robot.q_lower + 2 * margin, -np.inf)
        hi = np.where(np.isfinite(robot.q_upper), robot.q_upper - 2 * margin, np.inf)
        return np.clip(c, lo, hi)

    @property
    def size(self) -> int:
        """Number of raw coefficients 2·n·N."""
        return 2 * self.n * self.N

    def trajectory(self, x: np.ndarray, duration: float | None = None) -> ExcitingTrajectory:
        """The feasible trajectory of raw coefficients x (size 2·n·N)."""
        a, b = np.asarray(x, dtype=float).reshape(2, 1, self.n, self.N)
        ell = np.arange(1, self.N + 1, dtype=float)
        a = a - a.mean(axis=-1, keepdims=True)
        b = b - (b @ ell)[..., None] * ell / (ell @ ell)
        amp = np.hypot(a, b)
        worst = np.max(
            [
                (amp / self._wl).sum(-1) / self._dq,
                amp.sum(-1) / self._v,
                (amp * self._wl).sum(-1) / self._a,
            ],
            axis=0,
        )
        scale = self._safety / np.where(worst > 0, worst, 1.0)
        a, b = a * scale[..., None], b * scale[..., None]
        period = 1.0 / self.f
        traj = ExcitingTrajectory(self.q_center, a, b, self.f, duration or period)
        shrink = self._tree_shrink(traj)
        if shrink < 1.0:
            traj = ExcitingTrajectory(
                self.q_center, a * shrink, b * shrink, self.f, duration or period
            )
        return traj

    def _tree_shrink(self, traj: ExcitingTrajectory) -> float:
        """Common factor ≤ 1 keeping every tree joint inside its limits on the grid."""
        dq_tree = (traj.sample(self._t).pos[:, 0] - self.q_center) @ self._G.T
        c_tree = self._G @ self.q_center
        up, down = dq_tree.max(axis=0), -dq_tree.min(axis=0)
        room_up, room_down = self._thi - c_tree, c_tree - self._tlo
        with np.errstate(divide="ignore", invalid="ignore"):
            ratios = np.concatenate([room_up / up, room_down / down])
        ratios = ratios[np.isfinite(ratios) & (ratios >= 0)]
        return float(min(1.0, ratios.min())) if ratios.size else 1.0

    def base_regressor(self, traj: ExcitingTrajectory) -> np.ndarray:
        """Base regressor over one period, shape (n_samples, n, b)."""
        ref = traj.sample(self._t)
        W = self.regressor.matrix(ref.pos[:, 0], ref.vel[:, 0], ref.acc[:, 0])
        return self.base.project(W)

    def cost(self, x: np.ndarray) -> float:
        """Criterion of raw coefficients x (lower is better)."""
        W = self.base_regressor(self.trajectory(x))
        W = W.reshape(-1, W.shape[-1])
        norms = np.linalg.norm(W, axis=0)
        if np.any(norms == 0):
            return 1e6
        s = np.linalg.svd(W / norms, compute_uv=False)
        if s[-1] <= 0:
            return 1e6
        if self.criterion == "cond":
            return float(np.log(s[0] / s[-1]))
        return float(-2.0 * np.sum(np.log(s)))


def design_excitation(
    problem: ExcitationProblem,
    n_random: int = 30,
    n_restarts: int = 3,
    maxiter: int = 30,
    seed: int = 0,
    duration: float | None = None,
) -> ExcitationDesign:
    """Random search over feasible trajectories, then L-BFGS-B refinement of the best ones.

    Args:
        problem: The excitation problem.
        n_random: Random draws (also the reference distribution of the report).
        n_restarts: How many of the best draws are refined.
        maxiter: L-BFGS-B iterations per restart (finite-difference gradient).
        seed: Seed of the random draws.
        duration: Duration given to the returned trajectory [s]; default one period.

    Returns:
        The best trajectory and the condition numbers of the random draws.
    """
    if n_random < 1 or not 0 <= n_restarts <= n_random:
        raise ConfigError("need n_random >= 1 and 0 <= n_restarts <= n_random")
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1.0, 1.0, (n_random, problem.size))
    costs = np.array([problem.cost(x) for x in X])
    conds = np.array([condition_number(problem.base_regressor(problem.trajectory(x))) for x in X])
    best_x, best_c = X[np.argmin(costs)], costs.min()
    bounds = [(-1.0, 1.0)] * problem.size
    for i in np.argsort(costs)[:n_restarts]:
        res = minimize(
            problem.cost,
            X[i],
            method="L-BFGS-B",
            bounds=bounds,
            options={"maxiter": maxiter, "eps": 1e-4},
        )
        if res.fun < best_c:
            best_x, best_c = res.x, float(res.fun)
    traj = problem.trajectory(best_x, duration)
    return ExcitationDesign(
        trajectory=traj,
        condition_number=condition_number(problem.base_regressor(traj)),
        random_condition_numbers=readonly(conds),
        criterion=problem.criterion,
    )
