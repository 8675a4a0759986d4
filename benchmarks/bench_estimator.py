"""Cost per call of the online estimator from Python (PHANToM and Panda), in µs per call.

    python benchmarks/bench_estimator.py [--calls 20000]

Times ``Estimator.update`` (checked inputs, an ``Estimate`` result) and ``update_into`` (the
raw buffer) with and without a given velocity, after a warm-up call (the first build of an
estimator compiles its step, 15–35 s; printed separately). Goals: ≤ 20 µs per call on the
PHANToM, ≤ 40 µs on the Panda.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from phantom_ctrl.estimator import Estimator

ROBOTS = {
    "phantom": {"robot": {"name": "phantom"}, "estimate": {"mass_matrix": 0.001}},
    "panda": {"robot": {"name": "panda", "ee_frame": "panda_hand_tcp"},
              "estimate": {"mass_matrix": None}},
}


def bench(name: str, calls: int) -> None:
    """Print the per-call costs for one robot."""
    cfg = dict(ROBOTS[name], observers=["ndob"])
    t0 = time.perf_counter()
    est = Estimator.from_config(cfg)
    rng = np.random.default_rng(0)
    q = np.ascontiguousarray(rng.uniform(-0.3, 0.3, est.n))
    v, tau = np.zeros(est.n), np.zeros(est.n)
    est.update_into(q, tau, v)
    est.update_into(q, tau)
    print(f"{name}: build + first calls {time.perf_counter() - t0:.1f} s (compilation)")
    for label, fn, args in (("update(t, q, tau, v)", est.update, (0.0, q, tau, v)),
                            ("update_into(q, tau, v)", est.update_into, (q, tau, v)),
                            ("update_into(q, tau)", est.update_into, (q, tau))):
        t = time.perf_counter()
        for _ in range(calls):
            fn(*args)
        us = 1e6 * (time.perf_counter() - t) / calls
        print(f"  {label:<24} {us:7.2f} µs per call  ({us / 10:.1f} % of a 1 ms period)")


def main() -> None:
    """Run the benchmark for both robots."""
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--calls", type=int, default=20000)
    args = p.parse_args()
    for name in ROBOTS:
        bench(name, args.calls)


if __name__ == "__main__":
    main()
