"""Set-point holds joined by slow quintic approaches: zero-velocity training data.

The paper's fNN never sees the robot at rest (§III-F, "Limitations"): its exciting trajectories
only pass through zero velocity. A :class:`HoldsTrajectory` covers the set-point regime: from
the start point it approaches a sequence of targets, each with a quintic (C2, rest-to-rest)
blend of ``approach_time`` followed by a hold of ``hold_time`` at rest, and holds the last
target to the end of the horizon. It works in task space ([m]) or in joint space ([rad]).
"""

from __future__ import annotations

import numpy as np

from phantom_ctrl.errors import ConfigError, ShapeError
from phantom_ctrl.model.terms import readonly
from phantom_ctrl.trajectories._validate import as_runs, as_times, positive, run_count
from phantom_ctrl.trajectories.base import Reference
from phantom_ctrl.trajectories.figure_eight import quintic_blend

__all__ = ["HoldsTrajectory"]


def _box(half_range: float | np.ndarray | list[float], d: int) -> np.ndarray:
    """A positive half-width given as a scalar or per axis, shape (d,)."""
    half = np.asarray(half_range, dtype=float)
    if half.ndim > 1 or (half.ndim == 1 and half.shape[0] != d):
        raise ShapeError(f"half_range must be a scalar or have {d} entries, got {half.shape}")
    half = np.broadcast_to(half, (d,)).copy()
    if not np.all(np.isfinite(half)) or np.any(half <= 0.0):
        raise ConfigError(f"half_range must be finite and > 0, got {half_range!r}")
    return half


class HoldsTrajectory:
    """Rest-to-rest quintic approaches to per-run targets, each followed by a hold.

    Segment i (i = 0 … m−1) spans [i·T, (i+1)·T) with T = approach_time + hold_time: the
    reference moves from target i−1 (target −1 is ``start``) to target i along
    p(t) = p_{i−1} + σ(t − i·T)·(p_i − p_{i−1}) with the quintic blend σ of
    :func:`~phantom_ctrl.trajectories.figure_eight.quintic_blend` (zero velocity and
    acceleration at both ends), then holds p_i at rest. After the last segment it holds p_{m−1}.
    σ ∈ [0, 1] is monotone, so the path stays in the convex hull of the targets.

    Args:
        start: Start point, shape (d,) or (B, d) [m] or [rad].
        targets: Targets, shape (m, d) (same for every run) or (B, m, d).
        approach_time: Duration of every approach [s].
        hold_time: Duration of every hold [s].
        space: ``"task"`` (positions [m]) or ``"joint"`` ([rad]).

    Raises:
        ShapeError: On inconsistent shapes or non-finite points.
        ConfigError: On non-positive durations or an unknown space.
    """

    def __init__(
        self,
        start: np.ndarray | list[float],
        targets: np.ndarray,
        approach_time: float = 2.0,
        hold_time: float = 2.0,
        space: str = "task",
    ):
        if space not in ("task", "joint"):
            raise ConfigError(f"space must be 'task' or 'joint', got {space!r}")
        tg = np.asarray(targets, dtype=float)
        if tg.ndim == 2:
            tg = tg[None]
        if tg.ndim != 3 or tg.shape[1] < 1 or not np.all(np.isfinite(tg)):
            raise ShapeError(f"targets must be finite with shape (m, d) or (B, m, d), got "
                             f"{np.shape(targets)}")
        d = tg.shape[2]
        p0 = as_runs(start, d, tg.shape[0], "start")
        if tg.shape[0] == 1 and p0.shape[0] > 1:
            tg = np.repeat(tg, p0.shape[0], axis=0)
        if tg.shape[0] != p0.shape[0]:
            raise ShapeError(f"start has {p0.shape[0]} runs, targets {tg.shape[0]}")
        self.space = space
        self.approach_time = positive(approach_time, "approach_time")
        self.hold_time = positive(hold_time, "hold_time")
        self._start = readonly(p0)
        self._targets = readonly(tg.copy())

    @classmethod
    def random(
        cls,
        start: np.ndarray | list[float],
        half_range: float | np.ndarray | list[float],
        n_targets: int,
        approach_time: float = 2.0,
        hold_time: float = 2.0,
        n_runs: int = 1,
        rng_or_seed: np.random.Generator | int = 0,
        space: str = "task",
        lower: np.ndarray | list[float] | None = None,
        upper: np.ndarray | list[float] | None = None,
    ) -> HoldsTrajectory:
        """Targets drawn uniformly in the box start ± half_range (clipped to lower/upper).

        Args:
            start: Start point (box centre), shape (d,) or (B, d) [m] or [rad].
            half_range: Box half-width, scalar or (d,), > 0.
            n_targets: Number of targets m per run (>= 1).
            approach_time: Duration of every approach [s].
            hold_time: Duration of every hold [s].
            n_runs: Number of runs B when ``start`` is a single point.
            rng_or_seed: Generator or seed (same seed, same targets).
            space: ``"task"`` or ``"joint"``.
            lower: Optional absolute lower bound of the box (e.g. joint limits), shape (d,).
            upper: Optional absolute upper bound, shape (d,).
        """
        m = run_count(n_targets)
        rng = np.random.default_rng(rng_or_seed)
        p0 = np.asarray(start, dtype=float)
        d = p0.shape[-1]
        p0 = as_runs(p0, d, n_runs, "start")
        half = _box(half_range, d)
        lo, hi = p0 - half, p0 + half
        if lower is not None:
            lo = np.maximum(lo, np.asarray(lower, dtype=float))
        if upper is not None:
            hi = np.minimum(hi, np.asarray(upper, dtype=float))
        if np.any(lo > p0) or np.any(hi < p0):
            raise ConfigError("start must lie inside lower/upper")
        u = rng.uniform(size=(p0.shape[0], m, d))
        targets = lo[:, None, :] + u * (hi - lo)[:, None, :]
        return cls(p0, targets, approach_time, hold_time, space)

    @property
    def start(self) -> np.ndarray:
        """Start point, shape (B, d) (read-only)."""
        return self._start

    @property
    def targets(self) -> np.ndarray:
        """Targets, shape (B, m, d) (read-only)."""
        return self._targets

    @property
    def period(self) -> float:
        """Duration of one approach-and-hold segment T [s]."""
        return self.approach_time + self.hold_time

    def is_holding(self, t: np.ndarray) -> np.ndarray:
        """True where the reference is at rest (a hold, or before/after the segments), (K,)."""
        t = as_times(t)
        seg = np.floor(t / self.period)
        local = t - seg * self.period
        last = self._targets.shape[1]
        return (t < 0.0) | (seg >= last) | (local >= self.approach_time)

    def sample(self, t: np.ndarray) -> Reference:
        """Sample the reference at the times ``t`` (K,) [s]; arrays have shape (K, B, d)."""
        t = as_times(t)
        m = self._targets.shape[1]
        seg = np.clip(np.floor(t / self.period).astype(int), 0, m - 1)
        waypoints = np.concatenate([self._start[:, None, :], self._targets], axis=1)
        p_from = waypoints[:, seg].transpose(1, 0, 2)
        delta = waypoints[:, seg + 1].transpose(1, 0, 2) - p_from
        local = np.maximum(t - seg * self.period, 0.0)
        sg, dsg, ddsg = (a[:, None, None] for a in quintic_blend(local, self.approach_time))
        return Reference(space=self.space, pos=p_from + sg * delta, vel=dsg * delta,
                         acc=ddsg * delta)
