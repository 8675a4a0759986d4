"""Random exciting trajectories: finite Fourier series in joint space (docs/algorithms.md §6)."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from phantom_ctrl.components import TRAJECTORIES, Gain, Strict
from phantom_ctrl.errors import ConfigError, ShapeError
from phantom_ctrl.model.terms import readonly
from phantom_ctrl.trajectories._validate import as_runs, as_times, positive, run_count
from phantom_ctrl.trajectories.base import Reference

__all__ = ["ExcitingCfg", "ExcitingTrajectory"]


def _per_joint(value: float | np.ndarray | list[float], n: int, name: str) -> np.ndarray:
    """A positive limit given as a scalar or per joint, returned with shape (n,)."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim > 1 or (arr.ndim == 1 and arr.shape[0] != n):
        raise ShapeError(f"{name} must be a scalar or have shape ({n},), got {arr.shape}")
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0.0):
        raise ConfigError(f"{name} must be finite and > 0, got {value!r}")
    return np.broadcast_to(arr, (n,)).copy()


def _rng(rng_or_seed: np.random.Generator | int) -> np.random.Generator:
    """A Generator from a Generator (used as is) or an integer seed."""
    if isinstance(rng_or_seed, np.random.Generator):
        return rng_or_seed
    if isinstance(rng_or_seed, bool) or not isinstance(rng_or_seed, (int, np.integer)):
        raise ConfigError(f"rng_or_seed must be a numpy Generator or an int, got {rng_or_seed!r}")
    return np.random.default_rng(int(rng_or_seed))


def _limits(
    q_lower: np.ndarray | list[float],
    q_upper: np.ndarray | list[float],
    q_center: np.ndarray | None,
    margin: float,
    n_runs: int,
) -> tuple[np.ndarray, np.ndarray]:
    """Centre q0 (B, n) [rad] and allowed excursion Δq_max (B, n) [rad] from the joint range."""
    lo = np.asarray(q_lower, dtype=float)
    hi = np.asarray(q_upper, dtype=float)
    if lo.ndim != 1 or lo.shape != hi.shape or lo.shape[0] == 0:
        raise ShapeError(
            f"q_lower and q_upper must have the same shape (n,), got {lo.shape}, {hi.shape}"
        )
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))) or np.any(lo >= hi):
        raise ConfigError("joint limits must be finite with q_lower < q_upper for every joint")
    if not np.isfinite(margin) or margin < 0.0:
        raise ConfigError(f"margin must be finite and >= 0, got {margin!r}")
    center = 0.5 * (lo + hi) if q_center is None else q_center
    q0 = as_runs(center, lo.shape[0], n_runs, "q_center")
    dq = np.minimum(hi - q0, q0 - lo) - margin
    if np.any(dq <= 0.0):
        raise ConfigError("q_center must lie inside the joint range by more than the margin")
    return q0, dq


def _rest_to_rest(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Project coefficients (B, n, N) so that Σ_l a_l = 0 and Σ_l l·b_l = 0 (q̇(0) = q̈(0) = 0)."""
    ell = np.arange(1, a.shape[-1] + 1, dtype=float)
    a = a - a.mean(axis=-1, keepdims=True)
    b = b - (b @ ell)[..., None] * ell / (ell @ ell)
    return a, b


class ExcitingTrajectory:
    """Finite Fourier series in joint space, one per run (docs/algorithms.md §6, Swevers et al.).

    For joint i of run r, with ω_f = 2π f_f and harmonics l = 1..N::

        q   = q0 + Σ_l [ a_l/(ω_f l) sin(ω_f l t) − b_l/(ω_f l) cos(ω_f l t) ]
        q̇   = Σ_l [ a_l cos(ω_f l t) + b_l sin(ω_f l t) ]
        q̈   = Σ_l ω_f l [ −a_l sin(ω_f l t) + b_l cos(ω_f l t) ]

    The series is periodic with period 1/f_f. Use :meth:`random` to draw one that respects
    joint, velocity and acceleration limits.

    Args:
        q_center: Centre q0 of each series, shape (n,) or (B, n) [rad].
        a: Cosine coefficients of q̇, shape (B, n, N) [rad/s].
        b: Sine coefficients of q̇, shape (B, n, N) [rad/s].
        base_frequency: Base frequency f_f [Hz].
        duration: Intended run horizon [s] (metadata for the engine; the series is defined
            for all t).

    Raises:
        ShapeError: On inconsistent or non-finite coefficient shapes.
        ConfigError: If base_frequency or duration is not > 0.
    """

    def __init__(
        self,
        q_center: np.ndarray,
        a: np.ndarray,
        b: np.ndarray,
        base_frequency: float = 0.1,
        duration: float = 20.0,
    ):
        a = np.array(a, dtype=float)
        b = np.array(b, dtype=float)
        if a.ndim != 3 or a.shape != b.shape or 0 in a.shape:
            raise ShapeError(f"a and b must share a shape (B, n, N), got {a.shape}, {b.shape}")
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
            raise ShapeError("a or b contains NaN or inf")
        self._q0 = readonly(as_runs(q_center, a.shape[1], a.shape[0], "q_center"))
        self.base_frequency = positive(base_frequency, "base_frequency")
        self.duration = positive(duration, "duration")
        self._wl = 2.0 * np.pi * self.base_frequency * np.arange(1, a.shape[2] + 1)
        self._a, self._b = readonly(a), readonly(b)
        self._a_q, self._b_q = a / self._wl, b / self._wl
        self._a_acc, self._b_acc = a * self._wl, b * self._wl

    @classmethod
    def random(
        cls,
        n_runs: int,
        q_lower: np.ndarray | list[float],
        q_upper: np.ndarray | list[float],
        v_max: float | np.ndarray | list[float],
        a_max: float | np.ndarray | list[float],
        *,
        n_harmonics: int = 5,
        base_frequency: float = 0.1,
        duration: float = 20.0,
        margin: float = 0.1,
        rng_or_seed: np.random.Generator | int,
        q_center: np.ndarray | None = None,
        safety: float = 0.9,
    ) -> ExcitingTrajectory:
        """Draw ``n_runs`` independent rest-to-rest series that respect the limits.

        Draws a, b ~ U(−1, 1), imposes Σ_l a_l = 0 and Σ_l l·b_l = 0 (rest-to-rest start),
        then scales each joint by s = safety · min(Δq_max/B_q, v_max/B_v, a_max/B_a) with the
        exact bounds B_q = Σ A_l/(ω_f l), B_v = Σ A_l, B_a = Σ ω_f l A_l, A_l = √(a_l² + b_l²).
        Hence |q − q0| ≤ safety·Δq_max, |q̇| ≤ safety·v_max, |q̈| ≤ safety·a_max for all t.
        Δq_max is the distance from q0 to the nearer limit minus ``margin``. Note that
        q(0) = q0 − Σ_l b_l/(ω_f l) is generally not q0 (see :attr:`start`).

        Args:
            n_runs: Number of runs B (one independent series each).
            q_lower: Lower joint limits, shape (n,) [rad].
            q_upper: Upper joint limits, shape (n,) [rad].
            v_max: Velocity limit, scalar or (n,) [rad/s].
            a_max: Acceleration limit, scalar or (n,) [rad/s²].
            n_harmonics: Number of harmonics N (>= 2, needed for a rest-to-rest start).
            base_frequency: Base frequency f_f [Hz].
            duration: Intended run horizon [s].
            margin: Distance kept from the joint limits [rad].
            rng_or_seed: numpy Generator or integer seed (same seed, same bits).
            q_center: Centre q0, shape (n,) or (B, n) [rad]; default mid-range.
            safety: Factor in (0, 1] applied to the scale (0.9 in docs/algorithms.md §6).

        Returns:
            The trajectory, coefficients of shape (B, n, N).

        Raises:
            ConfigError: On out-of-range arguments.
            ShapeError: On wrong shapes.
        """
        n_runs = run_count(n_runs)
        if (
            isinstance(n_harmonics, bool)
            or not isinstance(n_harmonics, (int, np.integer))
            or n_harmonics < 2
        ):
            raise ConfigError(f"n_harmonics must be an integer >= 2, got {n_harmonics!r}")
        if not 0.0 < safety <= 1.0:
            raise ConfigError(f"safety must be in (0, 1], got {safety!r}")
        f = positive(base_frequency, "base_frequency")
        positive(duration, "duration")
        q0, dq = _limits(q_lower, q_upper, q_center, float(margin), n_runs)
        n = q0.shape[1]
        v_lim, a_lim = _per_joint(v_max, n, "v_max"), _per_joint(a_max, n, "a_max")
        rng = _rng(rng_or_seed)
        shape = (n_runs, n, int(n_harmonics))
        a, b = _rest_to_rest(rng.uniform(-1.0, 1.0, shape), rng.uniform(-1.0, 1.0, shape))
        wl = 2.0 * np.pi * f * np.arange(1, n_harmonics + 1)
        amp = np.hypot(a, b)
        ratios = [(amp / wl).sum(-1) / dq, amp.sum(-1) / v_lim, (amp * wl).sum(-1) / a_lim]
        worst = np.max(ratios, axis=0)
        scale = safety / np.where(worst > 0.0, worst, 1.0)
        return cls(q0, a * scale[..., None], b * scale[..., None], f, duration)

    @property
    def n_runs(self) -> int:
        """Number of runs B."""
        return int(self._a.shape[0])

    @property
    def q_center(self) -> np.ndarray:
        """Centre q0 of each series, shape (B, n) [rad] (read-only)."""
        return self._q0

    @property
    def coefficients(self) -> tuple[np.ndarray, np.ndarray]:
        """Coefficients (a, b) of q̇, each of shape (B, n, N) [rad/s] (read-only)."""
        return self._a, self._b

    @property
    def period(self) -> float:
        """Period 1/f_f of the series [s]."""
        return 1.0 / self.base_frequency

    @property
    def start(self) -> np.ndarray:
        """Joint position at t = 0, q0 − Σ_l b_l/(ω_f l), shape (B, n) [rad]."""
        return self._q0 - self._b_q.sum(axis=-1)

    def sample(self, t: np.ndarray) -> Reference:
        """Sample q, q̇, q̈ in closed form at the times ``t`` (K,) [s]; arrays (K, B, n)."""
        t = as_times(t)
        phase = np.multiply.outer(t, self._wl)
        s, c = np.sin(phase), np.cos(phase)

        def series(basis: np.ndarray, coef: np.ndarray) -> np.ndarray:
            return np.tensordot(basis, coef, axes=([1], [2]))

        pos = self._q0[None] + series(s, self._a_q) - series(c, self._b_q)
        vel = series(c, self._a) + series(s, self._b)
        acc = series(c, self._b_acc) - series(s, self._a_acc)
        return Reference(space="joint", pos=pos, vel=vel, acc=acc)


class ExcitingCfg(Strict):
    """Random finite Fourier series in joint space (docs/algorithms.md §6), one per run.

    The series moves within ``half_range`` [rad] of ``q_center`` (default: the start pose),
    intersected with the joint limits; v_max [rad/s], a_max [rad/s²] bound its derivatives.
    """

    type: Literal["exciting"]
    n_runs: int = Field(1, ge=1, le=100_000)
    q_center: list[float] | None = None
    half_range: Gain = 0.4
    n_harmonics: int = Field(5, ge=2, le=1000)
    base_frequency: float = Field(0.1, gt=0)
    v_max: Gain = 1.0
    a_max: Gain = 5.0
    margin: float = Field(0.1, ge=0)
    seed: int = Field(0, ge=0)


@TRAJECTORIES.register(ExcitingCfg)
def _from_config(tc: ExcitingCfg, robot, q_start: np.ndarray, duration: float):
    """One seeded exciting series per run, and the states (B, n) they start at (at rest)."""
    lower, upper, center = _exciting_box(tc, robot, q_start)
    traj = ExcitingTrajectory.random(
        tc.n_runs, lower, upper, tc.v_max, tc.a_max,
        n_harmonics=tc.n_harmonics, base_frequency=tc.base_frequency,
        duration=duration, margin=tc.margin, rng_or_seed=tc.seed, q_center=center,
    )
    q0 = np.array(traj.start)
    return traj, q0, np.zeros_like(q0)


def _exciting_box(
    tc: ExcitingCfg, robot, q_start: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Joint box [rad] of an exciting trajectory: centre ± half_range within the limits."""
    center = q_start if tc.q_center is None else np.asarray(tc.q_center, dtype=float)
    if center.shape != (robot.nv,):
        raise ConfigError(f"trajectory.q_center: expected {robot.nv} values, got {center.size}")
    half = np.asarray(tc.half_range, dtype=float)
    if half.ndim > 1 or half.size not in (1, robot.nv):
        raise ConfigError(f"trajectory.half_range: expected one value or {robot.nv} values "
                          f"[rad], got {half.size}")
    half = np.broadcast_to(half.reshape(-1), (robot.nv,))
    if np.any(half <= tc.margin):
        raise ConfigError("trajectory.half_range must exceed trajectory.margin [rad]")
    lower = np.maximum(robot.q_lower, center - half - tc.margin)
    upper = np.minimum(robot.q_upper, center + half + tc.margin)
    if np.any(center <= lower) or np.any(center >= upper):
        raise ConfigError("trajectory.q_center must lie inside the joint limits")
    return lower, upper, center
