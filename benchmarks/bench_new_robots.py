"""A new robot on the first try: the minimal config on every arm ``load_robot`` knows by name.

    python benchmarks/bench_new_robots.py [--duration 5] [ROBOT ...]

The config names only the robot (and, for one Kinova line, its end-effector link), a
figure-eight, ``controller: {type: impedance}``, ``observers: [ndob]`` without gains, 10 %
model error and friction off; every gain, the start posture and M̂ are the robot's defaults
(docs/getting-started.md, "Your robot in five minutes"). Per arm it prints the start posture's
σ_min, the tracking RMS after the first second [mm] and the NDOB's RMS error relative to the
RMS of τ_dist after the first second [%], against the targets ≤ 1 mm and ≤ 10 %. The test
suite runs two of these arms (``tests/sim/test_new_robot.py``); this is the full table.

The arms: every fixed-base example-robot-data model with ≥ 3 joints that loads as one serial
arm (not a humanoid, a hand, a mobile base or a two-armed robot), and the PHANToM.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

#: (name, end-effector frame or None for the default).
ARMS = [
    ("phantom", None), ("ur3", None), ("ur3_limited", None), ("ur3_gripper", None),
    ("ur5", None), ("ur5_limited", None), ("ur5_gripper", None), ("ur10", None),
    ("ur10_limited", None), ("panda", None), ("panda_collision", None), ("kinova", None),
    ("kinova", "j2s6s200_end_effector"), ("z1", None), ("xarm7", None), ("talos_arm", None),
    ("bravo7_no_ee", None), ("finger_edu", None),
]
#: Loaded by name but not one serial arm (the minimal config is not meant for them).
NOT_ARMS = ("baxter (two arms and a head)", "alex_* (humanoid upper bodies)",
            "allegro_*_hand (hands)", "tiago* (mobile bases)", "double_pendulum*, asr_twodof "
            "(2 joints)")


def minimal_config(name: str, ee_frame: str | None, duration: float) -> dict:
    """The config a new user writes first (module docstring)."""
    robot = {"name": name} if ee_frame is None else {"name": name, "ee_frame": ee_frame}
    return {"robot": robot, "sim": {"duration": duration}, "estimate": {"model_error": 0.1},
            "friction": {"enabled": False}, "controller": {"type": "impedance"},
            "observers": ["ndob"], "trajectory": {"type": "figure_eight"}}


def first_try(log, after_s: float = 1.0) -> tuple[float, float]:
    """(tracking RMS [mm], NDOB RMS error / τ_dist RMS [-]) after ``after_s``."""
    late = log.t >= after_s
    err = np.linalg.norm((log["x"] - log["x_des"])[late], axis=-1)
    dist = log["tau_dist"][late]
    miss = log["tau_hat_ndob"][late] - dist
    return 1e3 * float(np.sqrt(np.mean(err**2))), float(np.sqrt(np.mean(miss**2))
                                                        / np.sqrt(np.mean(dist**2)))


def main() -> None:
    """Print the table."""
    from phantom_ctrl.model.conditioning import weakest_singular_value
    from phantom_ctrl.sim.build import build
    from phantom_ctrl.sim.config import parse_config

    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("robots", nargs="*", help="names (default: every arm)")
    p.add_argument("--duration", type=float, default=5.0, help="simulated time [s]")
    args = p.parse_args()
    arms = [a for a in ARMS if not args.robots or a[0] in args.robots]
    print(f"minimal config, figure-eight, {args.duration:g} s, metrics after 1 s\n")
    print("| robot | ee frame | n | σ_min(J(q0)) [m] | tracking RMS [mm] | NDOB error / "
          "τ_dist RMS | wall [s] | result |")
    print("|---|---|---|---|---|---|---|---|")
    for name, ee in arms:
        t0 = time.perf_counter()
        try:
            built = build(parse_config(minimal_config(name, ee, args.duration)))
            log = built.simulation.run(built.q0, built.v0)
        except Exception as exc:  # noqa: BLE001 - a row of the table, whatever went wrong
            print(f"| {name} | {ee or 'default'} | | | | | | {type(exc).__name__}: {exc} |")
            continue
        robot = built.simulation.plant
        sigma = float(weakest_singular_value(robot, built.q0)[0])
        rms, rel = first_try(log)
        ok = "ok" if rms <= 1.0 and rel <= 0.1 else "MISSES"
        print(f"| {name} | {robot.ee_frame} | {robot.nv} | {sigma:.3f} | {rms:.4f} | "
              f"{100 * rel:.2f} % | {time.perf_counter() - t0:.1f} | {ok} |", flush=True)
    print(f"\nnot single arms (not run): {'; '.join(NOT_ARMS)}")


if __name__ == "__main__":
    main()
