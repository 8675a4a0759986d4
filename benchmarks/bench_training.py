"""Time trainbr fits on a paper-sized problem: 76,000 samples (38 runs x 20 s x 100 Hz), 6 -> 3.

Usage: python benchmarks/bench_training.py [--n-samples N] [--max-epochs E] [--n-jobs J]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from phantom_ctrl.learning import BayesianMLPRegressor, CascadeForwardRegressor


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


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--n-samples", type=int, default=76_000)
    parser.add_argument("--max-epochs", type=int, default=1000)
    parser.add_argument("--n-jobs", type=int, default=-1)
    args = parser.parse_args()
    x, y = synthetic(args.n_samples, seed=0)
    print(f"{args.n_samples} samples x 6 -> 3, max_epochs={args.max_epochs}, "
          f"n_jobs={args.n_jobs}, {os.cpu_count()} CPUs")
    for cls in (BayesianMLPRegressor, CascadeForwardRegressor):
        model = cls(max_epochs=args.max_epochs, n_jobs=args.n_jobs, random_state=0)
        start = time.perf_counter()
        model.fit(x, y)
        seconds = time.perf_counter() - start
        print(f"{cls.__name__:24s} {seconds:7.1f} s  epochs={model.n_epochs_:4d} "
              f"({1e3 * seconds / max(model.n_epochs_, 1):5.1f} ms/epoch)  "
              f"stop={model.stop_reason_:10s} n={model.n_params_} gamma={model.gamma_:6.1f} "
              f"noise_std={model.noise_std_:.2e}  R2={model.score(x, y):.4f}")


if __name__ == "__main__":
    main()
