"""Sweep throughput: simulated seconds per wall second for 1 and 2 local workers (and Dask).

A sweep of 8 figure-eight runs of 2 s (``--duration``) (configs/figure_eight_quick.yaml, model error
0/0.1/0.5/1.0 x NDOB/GMO compensation), each into a fresh folder so nothing is reused. The
wall time includes starting the worker processes (loky) or the LocalCluster; each case runs
twice, "cold" (first use in the process or workers) and "warm" (loky reuses its workers).

Run: python benchmarks/bench_sweep.py [--dask] [--duration 2.0]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

from phantom_ctrl.resources import config_dir
from phantom_ctrl.sweep import run_sweep
from phantom_ctrl.sweep.spec import load_sweep

SWEEP = {
    "base": str(config_dir() / "figure_eight_quick.yaml"),
    "grid": {"estimate.model_error": [0.0, 0.1, 0.5, 1.0]},
    "list": [
        {"observers": ["ndob"], "compensation.observer": "ndob"},
        {"observers": ["gmo"], "compensation.observer": "gmo"},
    ],
}


def bench(label: str, duration: float, **backend: object) -> None:
    sweep = load_sweep({**SWEEP, "fixed": {"sim.duration": duration}})
    simulated = sum(r.resolved["sim"]["duration"] for r in sweep.runs)
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        result = run_sweep(sweep, out, **backend)
        wall = time.perf_counter() - t0
    assert result.n_failed == 0, result.table.error.dropna().tolist()
    per_run = result.table.wall_s.mean()
    print(f"{label:<30} {len(sweep.runs)} runs x {duration:g} s: wall {wall:6.2f} s, "
          f"{simulated / wall:6.2f} simulated s / wall s (mean {per_run:.2f} s per run)")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--dask", action="store_true", help="also a 2-worker Dask LocalCluster")
    p.add_argument("--duration", type=float, default=2.0, help="simulated s per run")
    args = p.parse_args()
    print(f"cores: {os.cpu_count()}")
    # the first sweep of a process (and of each loky worker) also loads Numba's compiled loop
    # from its on-disk cache and imports the stack (≈ 1 s); a second sweep shows the steady cost
    bench("1 worker (in process), cold", args.duration, n_jobs=1)
    bench("1 worker (in process), warm", args.duration, n_jobs=1)
    bench("2 workers (joblib loky), cold", args.duration, n_jobs=2)
    bench("2 workers (joblib loky), warm", args.duration, n_jobs=2)
    if args.dask:
        bench("2 workers (Dask LocalCluster)", args.duration, local_cluster=2)


if __name__ == "__main__":
    main()
