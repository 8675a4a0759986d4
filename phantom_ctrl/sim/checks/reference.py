"""Whether the reference stays inside the joint limits and the reachable workspace.

The reference is sampled at up to :data:`SAMPLES` instants over the horizon.

* A joint-space reference (exciting, joint set-points) is compared with the joint limits
  directly: leaving them is refused (a ConfigError naming the joint, the value and the time).
* A task-space reference (figure-eight, task set-points) is reached from each run's start
  posture by damped least-squares Newton steps (the posture pulled back toward q0 in the
  null space, as the controller's posture term does). A path that takes a joint past
  its limit, or that these steps cannot reach within :data:`REACH_TOL_M`, is a warning: it is
  a prediction of the posture the controller will take, not a certainty for a redundant arm.

The finding's ratio is the smallest factor by which a joint's excursion toward a limit could
grow before reaching it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from phantom_ctrl.errors import ConfigError
from phantom_ctrl.sim.checks.report import Finding

__all__ = ["SAMPLES", "REACH_TOL_M", "reference_finding", "follow_task_path"]

#: Instants at which the reference is sampled.
SAMPLES = 100
#: Distance to the reference [m] beyond which the followed path counts as unreachable.
REACH_TOL_M = 1e-3
_LAMBDA = 1e-3  # [m] damping of the path-following steps
_PULL = 0.5  # share of the way back to q0, per step, in the null space
_ITERATIONS = 6
_MAX_STEP = 0.5  # [rad] per Newton step


def follow_task_path(robot: Any, q0: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Postures that reach the task positions x (S, B, 3) [m] from q0 (B, n) [rad].

    Damped least-squares Newton steps from each run's q0 for every sample at once (the
    posture pulled back toward q0 in the null space, as the controller's posture term does),
    each step at most :data:`_MAX_STEP` [rad].

    Returns:
        The postures (S, B, n) [rad] and the remaining distance to x (S, B) [m].
    """
    S, B, n = x.shape[0], q0.shape[0], q0.shape[1]
    home = np.broadcast_to(np.asarray(q0, dtype=float)[None], (S, B, n)).reshape(S * B, n)
    target = np.asarray(x, dtype=float).reshape(S * B, 3)
    q, eye = home.copy(), np.eye(n)
    for _ in range(_ITERATIONS):
        J = np.asarray(robot.jacobian(q))
        Jt = np.swapaxes(J, 1, 2)
        pinv = Jt @ np.linalg.inv(J @ Jt + _LAMBDA**2 * np.eye(3))
        step = np.einsum("kij,kj->ki", pinv, target - np.asarray(robot.fk(q)))
        step += _PULL * np.einsum("kij,kj->ki", eye - pinv @ J, home - q)
        size = np.linalg.norm(step, axis=1, keepdims=True)
        q = q + step * np.minimum(1.0, _MAX_STEP / np.maximum(size, 1e-300))
    miss = np.linalg.norm(target - np.asarray(robot.fk(q)), axis=-1)
    return q.reshape(S, B, n), miss.reshape(S, B)


def _excursion_ratio(q0: np.ndarray, Q: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> float:
    """The smallest (room to a limit) / (largest move toward it) over the bounded joints."""
    up = np.max(Q - q0[None], axis=(0, 1))
    down = np.max(q0[None] - Q, axis=(0, 1))
    room_up, room_down = np.min(hi - q0, axis=0), np.min(q0 - lo, axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.concatenate([np.where(up > 1e-12, room_up / up, np.inf),
                            np.where(down > 1e-12, room_down / down, np.inf)])
    r = r[np.isfinite(r)]
    return float(r.min()) if r.size else float("inf")


def _outside(Q: np.ndarray, t: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> str | None:
    """'joint i reaches v rad at t = … s (run b), outside [lo, hi] rad', or None."""
    bad = (Q < lo) | (Q > hi)
    if not bad.any():
        return None
    k, b, i = np.argwhere(bad)[0]
    where = f" (run {b})" if Q.shape[1] > 1 else ""
    return (f"joint {i + 1} reaches {Q[k, b, i]:.3f} rad at t = {t[k]:.2f} s{where}, outside "
            f"[{lo[i]:.3f}, {hi[i]:.3f}] rad")


def reference_finding(sim: Any, q0: np.ndarray) -> Finding:
    """The reference against the joint limits and the workspace (module docstring).

    Raises:
        ConfigError: A joint-space reference that leaves the joint limits.
    """
    robot, s = sim.plant, sim.settings
    t = np.linspace(0.0, (s.n_periods - 1) * s.dt, min(SAMPLES, s.n_periods))
    ref = sim.trajectory.sample(t)
    B = q0.shape[0]
    pos = np.broadcast_to(np.asarray(ref.pos, dtype=float), (len(t), B, ref.pos.shape[-1]))
    lo, hi = np.asarray(robot.q_lower, dtype=float), np.asarray(robot.q_upper, dtype=float)
    if ref.space == "joint":
        out = _outside(pos, t, lo, hi)
        if out is not None:
            raise ConfigError(f"trajectory: the reference leaves the joint limits: {out}; narrow "
                              "it (e.g. trajectory.half_range, margin) or move its centre")
        return Finding("reference", "ok", _excursion_ratio(q0, pos, lo, hi),
                       "the joint-space reference stays inside the joint limits")
    Q, miss = follow_task_path(robot, q0, pos)
    ratio = _excursion_ratio(q0, Q, lo, hi)
    out = _outside(Q, t, lo, hi)
    if out is not None:
        return Finding("reference", "warning", ratio, (
            f"the reference may leave the joint limits: following it from the start posture, "
            f"{out}; move the path (its centre, size) or robot.q0"))
    k, b = np.unravel_index(int(np.argmax(miss)), miss.shape)
    if miss[k, b] > REACH_TOL_M:
        return Finding("reference", "warning", ratio, (
            f"the reference may leave the reachable workspace: following it from the start "
            f"posture it stays {1e3 * miss[k, b]:.1f} mm away at t = {t[k]:.2f} s; move the "
            f"path (its centre, size) or robot.q0"))
    return Finding("reference", "ok", ratio, (
        f"the task-space reference stays reachable inside the joint limits (joint excursions "
        f"×{ratio:.3g} from the limits)"))
