"""Time trainbr fits on a paper-sized problem: 76,000 samples (38 runs x 20 s x 100 Hz), 6 -> 3.

Prints, for the fNN and the cNN, the fit's time per epoch and rows per second beside the floor
measured in the same process: one GEMM forming the whole Gram matrix ``u^T u`` of the Jacobian
features ``u = [d (x) z, h, 1, x~]`` (N x 97 for the fNN, N x 103 for the cNN) with BLAS on
``--n-jobs`` threads. The main job trains on 60,192 rows (``--n-samples 60192``).

Usage: python benchmarks/bench_training.py [--n-samples N] [--max-epochs E] [--n-jobs J]
    [--models fnn,cnn]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
from joblib import effective_n_jobs
from threadpoolctl import threadpool_limits

from phantom_ctrl.learning import BayesianMLPRegressor, CascadeForwardRegressor

MODELS = {"fnn": (BayesianMLPRegressor, 97), "cnn": (CascadeForwardRegressor, 103)}


def synthetic(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    x = rng.uniform(-1, 1, size=(n, 6)) * np.array([0.1, 0.1, 0.1, 0.5, 0.5, 0.5])
    y = np.column_stack([
        0.01 * np.sin(10 * x[:, 0]) + 0.005 * x[:, 3] + 0.004 * np.tanh(20 * x[:, 3]),
        0.05 * np.tanh(2 * x[:, 4]) + 0.2 * x[:, 1] * x[:, 5],
        0.03 * x[:, 2] * x[:, 5] + 0.1 * x[:, 0]
        + 0.02 * np.sign(x[:, 5]) * (1 - np.exp(-abs(x[:, 5]) / 0.02)),
    ])
    return x, y + rng.standard_normal(y.shape) * np.array([2e-4, 1e-3, 5e-4])


def gram_floor(n_rows: int, n_cols: int, n_threads: int, repeat: int = 9) -> float:
    """Best seconds of one ``u^T u`` (numpy, BLAS on ``n_threads``) for a random N x n_u.

    The best of ``repeat``, not the median: on a shared machine a threaded GEMM whose second
    thread loses its core takes many times longer, and the floor is what the product costs.
    """
    u = np.random.default_rng(0).standard_normal((n_rows, n_cols))
    times = []
    with threadpool_limits(limits=n_threads, user_api="blas"):
        for _ in range(repeat):
            start = time.perf_counter()
            u.T @ u
            times.append(time.perf_counter() - start)
    return float(np.min(times))


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--n-samples", type=int, default=76_000)
    parser.add_argument("--max-epochs", type=int, default=1000)
    parser.add_argument("--n-jobs", type=int, default=-1)
    parser.add_argument("--models", default="fnn,cnn")
    args = parser.parse_args()
    n, threads = args.n_samples, int(effective_n_jobs(args.n_jobs))
    x, y = synthetic(n, seed=0)
    print(f"{n} samples x 6 -> 3, max_epochs={args.max_epochs}, n_jobs={args.n_jobs} "
          f"({threads} threads), {os.cpu_count()} CPUs")
    for name in args.models.split(","):
        cls, n_cols = MODELS[name]
        floor, floor_1 = gram_floor(n, n_cols, threads), gram_floor(n, n_cols, 1)
        print(f"{name}: floor, one GEMM u^T u ({n} x {n_cols}): {1e3 * floor:5.1f} ms on "
              f"{threads} threads ({n * n_cols**2 / floor / 1e9:4.1f} GMAC/s), "
              f"{1e3 * floor_1:5.1f} ms on 1")
        model = cls(max_epochs=args.max_epochs, n_jobs=args.n_jobs, random_state=0)
        start, cpu = time.perf_counter(), time.process_time()
        model.fit(x, y)
        seconds, cpu = time.perf_counter() - start, time.process_time() - cpu
        per_epoch = seconds / max(model.n_epochs_, 1)
        print(f"{cls.__name__:24s} {seconds:7.1f} s  epochs={model.n_epochs_:4d} "
              f"({1e3 * per_epoch:5.1f} ms/epoch = {per_epoch / floor:4.2f} x floor, "
              f"{n / per_epoch / 1e6:5.2f} M rows/s, CPU {1e3 * cpu / max(model.n_epochs_, 1):5.1f}"
              f" ms/epoch)  stop={model.stop_reason_:10s} n={model.n_params_} "
              f"gamma={model.gamma_:6.1f} noise_std={model.noise_std_:.2e}  "
              f"R2={model.score(x, y):.4f}")

if __name__ == "__main__":
    main()
