"""Cost of the closed loop: one figure-eight run and a batch of exciting trajectories.

The Phantom with impedance control (Eq. 3), NDOB compensation (Eq. 7), Stribeck friction,
10 % model error and a 100 Hz log: the configuration of ``configs/figure_eight.yaml`` and
``configs/exciting.yaml``. Each case is timed several times (the machine is shared); the best
and the median wall time are printed with the real-time factor (simulated s per wall s).

Each is timed with the generic Pinocchio backend (NumPy engine) and with the Phantom's
closed-form ``analytic`` backend (``robot.backend: analytic``), on which ``sim.engine: auto``
runs the compiled loop of :mod:`phantom_ctrl.sim.core.kernel`; the batch also on the analytic
backend with the NumPy engine. The engine that ran is printed in brackets.

Run: ``python benchmarks/bench_sim.py [--single-s 20] [--batch-s 20] [--repeats 3]``.
Prints figures; it is not a timed test. By default both horizons are the paper's 20 s; a
shorter ``--batch-s`` gives the same cost per control period (it does not depend on the
horizon) in less time.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from phantom_ctrl.sim.build import build
from phantom_ctrl.sim.config import load_config


def time_run(path: str, overrides: list[str], repeats: int) -> tuple[list[float], int, int, dict]:
    """Wall times [s] of ``repeats`` runs, the number of control periods and runs, metrics."""
    from phantom_ctrl.sim.metrics import summarize

    cfg = load_config(path, overrides)
    times, log = [], None
    for _ in range(repeats):
        built = build(cfg)
        t0 = time.perf_counter()
        log = built.simulation.run(built.q0, built.v0, rng=np.random.default_rng(cfg.sim.seed))
        times.append(time.perf_counter() - t0)
    assert log is not None
    periods = int(round(cfg.sim.duration / cfg.sim.dt))
    return times, periods, log.n_runs, dict(summarize(log), engine=log.metadata["engine"])


def report(label: str, times: list[float], periods: int, runs: int, sim_s: float) -> None:
    best, med = min(times), float(np.median(times))
    print(f"{label}")
    print(f"  wall time        best {best:8.3f} s   median {med:8.3f} s  ({len(times)} repeats)")
    us = 1e6 / periods
    print(f"  per period       best {best * us:8.1f} µs  median {med * us:8.1f} µs")
    if runs > 1:
        print(f"  per run·period   best {best / periods / runs * 1e6:8.2f} µs")
    print(f"  real-time factor best {runs * sim_s / best:8.1f}×  median {runs * sim_s / med:8.1f}×"
          + ("  (aggregate over runs)" if runs > 1 else ""))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--single-s", type=float, default=20.0, help="figure-eight horizon [s]")
    p.add_argument("--batch-s", type=float, default=20.0, help="exciting batch horizon [s]")
    p.add_argument("--batch", type=int, default=38, help="number of exciting trajectories")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--observer-s", type=float, default=2.0,
                   help="horizon of the per-observer cost runs [s]")
    p.add_argument("--observers", nargs="+", choices=OBSERVER_ROWS, default=list(OBSERVER_ROWS),
                   help="the rows of the per-observer table (none: no observer)")
    a = p.parse_args()
    print(f"first compiled run (compilation, or loading Numba's on-disk cache): "
          f"{warm_up():.2f} s, not counted below")
    single = [f"sim.duration={a.single_s}"]
    for label, extra in (("robot.backend: pinocchio, NumPy engine", PINOCCHIO),
                         ("robot.backend: auto (analytic), sim.engine: auto (compiled)", [])):
        times, K, B, m = time_run("configs/figure_eight.yaml", single + extra, a.repeats)
        report(f"figure-eight, 1 run, {a.single_s:g} s (impedance + NDOB + friction + log), "
               f"{label} [{m['engine']}]", times, K, B, a.single_s)
        print(f"  tracking RMS     {m['tracking_rms_mm'][0]:.4f} mm")
    note = f"{a.batch} exciting trajectories, {a.batch_s:g} s each"
    if a.batch_s != 20.0:
        note += f" (the 20 s data set costs {20.0 / a.batch_s:g}× this wall time)"
    batch = [f"sim.duration={a.batch_s}", f"trajectory.n_runs={a.batch}"]
    for label, extra in (("robot.backend: pinocchio, NumPy engine", PINOCCHIO),
                         ("robot.backend: analytic, sim.engine: numpy", ["sim.engine=numpy"]),
                         ("robot.backend: auto (analytic), sim.engine: auto (compiled)", []),
                         ("compiled loop, sim.threads: 0 (one thread per core)",
                          ["sim.threads=0"])):
        times, K, B, m = time_run("configs/exciting.yaml", batch + extra, a.repeats)
        report(f"{note}, {label} [{m['engine']}]", times, K, B, a.batch_s)
    observer_costs(a.repeats, a.observer_s, a.observers)


PINOCCHIO = ["robot.backend=pinocchio"]
OBSERVER_ROWS = ("none", "ndob", "gmo", "eso", "eso_position", "dkf")


def warm_up() -> float:
    """Wall time [s] of a first short compiled run (compiles, or loads the cache)."""
    t0 = time.perf_counter()
    time_run("configs/figure_eight.yaml", ["sim.duration=0.01"], 1)
    return time.perf_counter() - t0


def observer_costs(repeats: int, duration: float = 2.0,
                   names: tuple[str, ...] | list[str] = OBSERVER_ROWS) -> None:
    """Per-period cost of one figure-eight run with each observer (and with none), both engines.

    NumPy engine on the Pinocchio backend; compiled loop on the default closed-form backend.
    """
    print(f"per-period cost by observer (figure-eight, 1 run, {duration:g} s, best of {repeats})")
    print(f"  {'observer':13s} {'NumPy engine (Pinocchio)':>34s} {'compiled loop':>30s}")
    base: dict[str, float] = {}
    for name in names:
        if name == "none":
            sets = ["observers=[]", "compensation.source=none"]
        else:
            sets = [f"observers=[{name}]", f"compensation.observer={name}"]
        cells = []
        for engine, extra in (("numpy", PINOCCHIO), ("compiled", [])):
            times, K, _, m = time_run("configs/figure_eight.yaml",
                                      [f"sim.duration={duration}", *extra, *sets], repeats)
            assert m["engine"] == engine
            us = min(times) / K * 1e6
            base.setdefault(engine, us)
            extra_us = "" if name == "none" else f" (+{us - base[engine]:5.2f})"
            cells.append(f"{us:7.2f} µs{extra_us}")
        print(f"  {name:13s} {cells[0]:>34s} {cells[1]:>30s}")


if __name__ == "__main__":
    main()
