"""The compiled loop on three robots (PHANToM, UR5, Panda) beside a hand-written Pinocchio loop.

For each robot one 20 s figure-eight run of its shipped configuration (impedance control,
null-space posture term on the UR5 and Panda, NDOB compensation, Stribeck friction, 10 %
model error, 100 Hz log) — ``configs/figure_eight.yaml`` for the PHANToM, the ``base:``
section of ``configs/ur5_framework.yaml`` / ``configs/panda_framework.yaml`` with the
figure-eight reference — and a batch of 38 exciting runs of the same configuration spread
over both cores (``sim.threads: 0``). For the UR5 and the Panda the same controller written
by hand on NumPy + Pinocchio (:mod:`handwritten`) is timed in the same process.

Run: ``python benchmarks/bench_robots.py [--duration 20] [--batch-s 5] [--repeats 3]``.
Prints µs per control period, the real-time factor (simulated s per wall s) and the ratio to
the hand-written loop; it is not a timed test. The batch horizon is shorter by default: the
cost per period does not depend on it.
"""

from __future__ import annotations

import argparse
import copy
import sys
import time
from pathlib import Path

import numpy as np

from phantom_ctrl.resources import config_dir
from phantom_ctrl.sim.build import build
from phantom_ctrl.sim.config import parse_config, read_yaml

HERE = Path(__file__).resolve().parent
CONFIGS = config_dir()
ROBOTS = {"phantom": "figure_eight.yaml", "ur5": "ur5_framework.yaml",
          "panda": "panda_framework.yaml"}


def robot_config(robot: str) -> dict:
    """The robot's shipped simulation config (the ``base:`` of an experiment file)."""
    raw = read_yaml(CONFIGS / ROBOTS[robot])
    return copy.deepcopy(raw.get("base", raw))


def time_config(raw: dict, repeats: int) -> tuple[float, int, int, str]:
    """Best wall time [s] of ``repeats`` runs, control periods, runs and the engine."""
    cfg = parse_config(raw)
    best, engine, runs = np.inf, "", 1
    for _ in range(repeats):
        built = build(cfg)
        t0 = time.perf_counter()
        log = built.simulation.run(built.q0, built.v0, rng=np.random.default_rng(cfg.sim.seed))
        best = min(best, time.perf_counter() - t0)
        engine, runs = log.metadata["engine"], log.n_runs
    return best, int(round(cfg.sim.duration / cfg.sim.dt)), runs, engine


def single(robot: str, duration: float) -> dict:
    raw = robot_config(robot)
    raw["sim"] = dict(raw.get("sim", {}), duration=duration)
    if robot != "phantom":
        raw["trajectory"] = {"type": "figure_eight"}
    return raw


def batch(robot: str, duration: float, runs: int) -> dict:
    raw = robot_config(robot)
    raw["sim"] = dict(raw.get("sim", {}), duration=duration, threads=0)
    if robot == "phantom":
        raw["trajectory"] = {"type": "exciting", "n_harmonics": 5, "base_frequency": 0.1,
                             "v_max": 1.0, "a_max": 5.0}
    raw["trajectory"] = dict(raw["trajectory"], n_runs=runs)
    return raw


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--duration", type=float, default=20.0, help="single-run horizon [s]")
    p.add_argument("--batch-s", type=float, default=5.0, help="batch horizon [s]")
    p.add_argument("--runs", type=int, default=38, help="runs in the batch")
    p.add_argument("--repeats", type=int, default=3)
    a = p.parse_args()
    sys.path.insert(0, str(HERE))
    import handwritten

    t0 = time.perf_counter()
    for robot in ROBOTS:  # compile (or load the cache) and build each robot's model once
        time_config(single(robot, 0.01), 1)
    print(f"first runs (compilation or Numba's cache, robot models): "
          f"{time.perf_counter() - t0:.1f} s, not counted below")
    header = (f"{'robot':8s} {'case':44s} {'µs per period':>14s} {'real-time factor':>17s}"
              f" {'vs hand-written':>16s}")
    print(header)
    for robot in ROBOTS:
        wall, K, _, engine = time_config(single(robot, a.duration), a.repeats)
        us = wall / K * 1e6
        hand_us = None
        if robot != "phantom":
            cfg = handwritten.load(robot)
            handwritten.run(cfg, duration=1.0)
            hand = min(_timed(handwritten.run, cfg, a.duration) for _ in range(a.repeats))
            hand_us = hand / K * 1e6
        ratio = "" if hand_us is None else f"{hand_us / us:14.1f}×"
        print(f"{robot:8s} {'one ' + f'{a.duration:g}' + ' s run [' + engine + ']':44s} "
              f"{us:14.2f} {a.duration / wall:16.0f}× {ratio:>16s}")
        if hand_us is not None:
            print(f"{robot:8s} {'the same loop hand-written on Pinocchio':44s} {hand_us:14.2f} "
                  f"{a.duration / (hand_us * K * 1e-6):16.0f}× {'1.0×':>16s}")
        wall, K, B, engine = time_config(batch(robot, a.batch_s, a.runs), a.repeats)
        label = f"{B} exciting runs, sim.threads: 0 [{engine}]"
        print(f"{robot:8s} {label:44s} {wall / K / B * 1e6:14.2f} "
              f"{B * a.batch_s / wall:16.0f}× {'(aggregate)':>16s}")


def _timed(fn, *args) -> float:
    t0 = time.perf_counter()
    fn(*args)
    return time.perf_counter() - t0


if __name__ == "__main__":
    main()
