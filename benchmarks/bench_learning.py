"""Learning benchmark: dataset collection and training time on the paper's full dataset.

Prints the wall time to collect the 38 x 20 s free-motion batch (1 kHz control, 100 Hz
samples), the training time of each model on all ~75,000 rows, and the wall time of the whole
``configs/framework.yaml`` run (target: <= 2 minutes on the 2-core machine).

    python benchmarks/bench_learning.py [--epochs N]
"""

from __future__ import annotations

import argparse
import time

from phantom_ctrl.experiments.paper import framework as fw
from phantom_ctrl.learning import NARXRegressor
from phantom_ctrl.learning.factory import ModelCfg, make_regressor
from phantom_ctrl.reproduce import load_experiment


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--epochs", type=int, default=None, help="override the config's max_epochs")
    args = p.parse_args()
    _, base, params = load_experiment("framework")
    if args.epochs:
        params = params.model_copy(update={"model": params.model.model_copy(
            update={"max_epochs": args.epochs})})
    t0 = time.perf_counter()
    data = fw.collect_training(params, base)
    t_collect = time.perf_counter() - t0
    sim_s = params.n_train * params.train_duration
    print(f"collect {params.n_train} x {params.train_duration:.0f} s trajectories: "
          f"{t_collect:.1f} s wall ({sim_s / t_collect:.0f}x real time aggregate), "
          f"{data.n_rows} rows")
    total_train = 0.0
    for kind in ("bayesian", "cascade", "mlp"):
        model = make_regressor(ModelCfg(**dict(params.model.model_dump(), type=kind)))
        t0 = time.perf_counter()
        model.fit(data.X, data.y)
        dt = time.perf_counter() - t0
        total_train += dt if kind == "bayesian" else 0.0
        extra = f", {model.n_epochs_} epochs, gamma {model.gamma_:.1f}" if kind != "mlp" else ""
        print(f"train {kind:9s}: {dt:6.1f} s{extra}")
    narx = NARXRegressor(max_epochs=200, respect_boundaries=False, random_state=0)
    t0 = time.perf_counter()
    narx.fit(data.X, data.y, groups=data.run)
    print(f"train narx     : {time.perf_counter() - t0:6.1f} s (200 epochs)")
    t0 = time.perf_counter()
    tests = fw.simulate_tests(params, base)
    t_tests = time.perf_counter() - t0
    print(f"simulate the two {params.test_duration:.0f} s test sets: {t_tests:.1f} s")
    est = t_collect + total_train + t_tests
    print(f"framework.yaml estimate (collect + fNN + tests): {est:.0f} s (target <= 120 s)")
    del tests


if __name__ == "__main__":
    main()
