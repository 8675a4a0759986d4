"""Run the estimator online at 1 kHz against a simulated device, and print the loop's jitter.

    python examples/online_estimator.py [--model out/learned/model.joblib] [--seconds 3]

``SimulatedDevice`` has the read/write interface a real driver implements (``read()`` →
joint angles [rad], ``write(tau)`` [N·m], ``period`` [s]); here it integrates the PHANToM's
rigid-body dynamics with friction and a 22 g payload. The loop is paced by a rate limiter
(sleep, then spin to the next 1 ms deadline; a missed deadline starts the next period at once
and is counted as an overrun), computes a PD + gravity torque, sends it, and
updates the estimator with (t, q, τ). At the end it prints the period jitter (p50 / p99 of
the measured period [µs]), the estimator's cost per call [µs], and the estimated payload
force against the true 0.216 N.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import phantom_ctrl as pc
from phantom_ctrl.estimator import Estimator

G = 9.81  # [m/s²]


class SimulatedDevice:
    """A PHANToM on the bench: ``read()`` angles [rad], ``write(tau)`` torque [N·m]."""

    period = 1e-3  # [s]

    def __init__(self, q0: np.ndarray, payload_kg: float = 0.022):
        self.robot = pc.load_phantom()
        self.q, self.v = np.array(q0, float), np.zeros(3)
        self.tau = np.zeros(3)
        self.F_payload = np.array([0.0, -payload_kg * G, 0.0])  # task frame, y up [N]

    def read(self) -> np.ndarray:
        """The joint angles [rad] now."""
        return self.q.copy()

    def write(self, tau: np.ndarray) -> None:
        """Apply tau [N·m] for one period (semi-implicit Euler of the rigid-body dynamics)."""
        t = self.robot.terms(self.q[None], self.v[None])
        friction = 0.01 * np.tanh(self.v / 0.01) + 0.005 * self.v
        rhs = tau + t.J[0].T @ self.F_payload - t.Cv[0] - t.g[0] - friction
        self.v = self.v + self.period * np.linalg.solve(t.M[0], rhs)
        self.q = self.q + self.period * self.v


def main(argv: list[str] | None = None) -> int:
    """Run the loop; returns the exit status."""
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--model", default=None,
                   help="a trained model.joblib or a learn folder (default: none)")
    p.add_argument("--seconds", type=float, default=3.0, help="loop duration [s]")
    args = p.parse_args(argv)
    print("building the estimator (the first build in an install compiles its step: "
          "docs/benchmarks.md) ...", flush=True)
    t0 = time.perf_counter()
    est = Estimator.from_config({"robot": {"name": "phantom"}, "observers": ["ndob"],
                                 "estimate": {"model_error": 0.1, "mass_matrix": 0.001}},
                                model=args.model)
    q0 = np.zeros(3)
    dev = SimulatedDevice(q0)
    robot = dev.robot
    est.reset(q0)
    est.update_into(q0, np.zeros(3))  # compile the step before the clock starts
    est.reset(q0)
    print(f"estimator built in {time.perf_counter() - t0:.1f} s "
          f"({'with' if args.model else 'without'} a network)")
    K, Kp, Kd = int(args.seconds / dev.period), 2.0, 0.05
    periods, costs, forces, overruns = [], [], [], 0
    q_prev, tau = q0.copy(), np.zeros(3)
    deadline = last = time.perf_counter()
    for k in range(K):
        deadline += dev.period
        if time.perf_counter() > deadline:  # missed: start the next period now, count it
            overruns += 1
            deadline = time.perf_counter()
        while (remaining := deadline - time.perf_counter()) > 2e-4:
            time.sleep(remaining - 2e-4)  # coarse sleep, then spin the last 0.2 ms
        while time.perf_counter() < deadline:
            pass
        now = time.perf_counter()
        if k:
            periods.append(now - last)
        last = now
        q = dev.read()
        v_fd = (q - q_prev) / dev.period
        q_prev = q
        g = robot.terms(q[None], np.zeros((1, 3))).g[0]
        tau = Kp * (q0 - q) - Kd * v_fd + g  # hold the start pose
        dev.write(tau)
        c0 = time.perf_counter()
        out = est.update_into(q, tau)
        costs.append(time.perf_counter() - c0)
        forces.append(out[4, :3].copy())
    us = 1e6 * np.asarray(periods)
    print(f"loop period [µs]: p50 {np.percentile(us, 50):.0f}, p99 {np.percentile(us, 99):.0f}, "
          f"max {us.max():.0f} (target {1e6 * dev.period:.0f})")
    jitter = np.abs(us - 1e6 * dev.period)
    print(f"jitter |period − 1 ms| [µs]: p50 {np.percentile(jitter, 50):.1f}, "
          f"p99 {np.percentile(jitter, 99):.1f}")
    print(f"overruns (a period started late): {overruns} of {K}")
    print(f"estimator cost per call [µs]: p50 {1e6 * np.median(costs):.1f}, "
          f"p99 {1e6 * np.percentile(costs, 99):.1f}")
    F = np.mean(forces[len(forces) // 2:], axis=0)
    print(f"estimated external force, last half [N]: {np.round(F, 3)} "
          f"(true payload weight {dev.F_payload.round(3)})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
