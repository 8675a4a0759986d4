"""Replaying the library's observers offline on a recorded segment.

The replay feeds every observer exactly what the 1 kHz loop feeds it (docs/design.md §3,
:mod:`phantom_ctrl.sim.engine`): at the first sample ``reset`` with the measured state and the
estimate model's terms there (the estimate is then zero); at every later sample k
``update(state_k, τ_cmd,k−1, terms_k, dt)``: the measured q_k, q̇_k, the torque commanded at
the previous sample (zero-order hold over the period that just ended) and the estimate terms
M̂, Ŝq̇, ĝ evaluated at the measured state. The observers are the same objects, built from the
same config section, as the simulator's, so a 1 kHz simulation log replays to its online
estimate up to round-off.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from phantom_ctrl.learn.segments import Segment
from phantom_ctrl.model.estimate import EstimateModel
from phantom_ctrl.model.robot import RobotModel
from phantom_ctrl.model.terms import DynamicsTerms, State
from phantom_ctrl.observers.base import Observer

__all__ = ["Replay", "replay_segment"]


@dataclass(frozen=True)
class Replay:
    """The observers' estimates and the task-space state along one segment.

    Attributes:
        x: End-effector position in the task frame (K, 3) [m].
        xdot: End-effector velocity in the task frame (K, 3) [m/s].
        tau_hat: Each observer's τ̂_dist (K, n) [N·m], by observer name.
    """

    x: np.ndarray
    xdot: np.ndarray
    tau_hat: Mapping[str, np.ndarray]


def _row(terms: DynamicsTerms, k: int) -> DynamicsTerms:
    s = slice(k, k + 1)
    return DynamicsTerms(M=terms.M[s], Cv=terms.Cv[s], g=terms.g[s], J=terms.J[s],
                         Jdot_v=terms.Jdot_v[s], x=terms.x[s], xdot=terms.xdot[s])


def replay_segment(
    robot: RobotModel,
    estimate: EstimateModel,
    observers: Mapping[str, Observer],
    segment: Segment,
    dt: float,
    torque: str = "commanded",
) -> Replay:
    """Run ``observers`` (fresh or reset here) over ``segment`` at the control period dt.

    Args:
        robot: The robot the log comes from (its kinematics give x, ẋ; its dynamics the
            estimate's scaled terms).
        estimate: The controller's estimate model the observers run on.
        observers: The observers by name; each is reset at the segment's first sample.
        segment: Samples on the control period.
        dt: Control period [s].
        torque: ``commanded`` (τ_k acts over the period after sample k: the update at k gets
            τ_{k−1}) or ``measured`` (τ_k is simultaneous with the state: the update at k gets
            τ_k).
    """
    q, v, tau = segment.q, segment.v, segment.tau_cmd
    true = robot.terms(q, v)
    est = estimate.terms(q, v, true)
    K = q.shape[0]
    lag = 0 if torque == "measured" else 1
    hats = {name: np.zeros_like(q) for name in observers}
    state0 = State(float(segment.t[0]), q[:1], v[:1])
    for obs in observers.values():
        obs.reset(state0, _row(est, 0))
    for k in range(1, K):
        state, terms_k, tau_prev = State(float(segment.t[k]), q[k:k + 1], v[k:k + 1]), \
            _row(est, k), tau[k - lag:k - lag + 1]
        for name, obs in observers.items():
            hats[name][k] = obs.update(state, tau_prev, terms_k, dt)[0]
    for a in hats.values():
        a.setflags(write=False)
    return Replay(np.array(true.x), np.array(true.xdot), hats)
