"""Predictive-std benchmark: cost per sample of the compiled mean and mean + std steps.

Prints µs/sample of ``TanhNetwork.predict`` (:func:`network_step`) and
``TanhNetwork.predict_std`` (:func:`network_std_step`: the quadratic forms with the
n_params x n_params posterior covariance) for the paper's 6-12-3 fNN and the cNN.

    python benchmarks/bench_std.py
"""

from __future__ import annotations

import time

import numpy as np

from phantom_ctrl.learning.mapminmax import MapMinMax
from phantom_ctrl.learning.network import NetLayout, TanhNetwork, initnw


def _per_sample_us(fn, n_rows: int, repeats: int = 5) -> float:
    fn()  # compile
    t0 = time.perf_counter()
    for _ in range(repeats):
        fn()
    return (time.perf_counter() - t0) / repeats / n_rows * 1e6


def main() -> None:
    rng = np.random.default_rng(0)
    X = rng.uniform(-0.05, 0.05, size=(20_000, 6))
    for direct, name in ((False, "fNN 6-12-3"), (True, "cNN 6-12-3")):
        layout = NetLayout(6, 12, 3, direct)
        net = TanhNetwork.from_packed(layout, initnw(layout, rng), MapMinMax.fit(X),
                                      MapMinMax.fit(rng.standard_normal((50, 3))))
        B = rng.standard_normal((layout.n_params, layout.n_params))
        Sigma = B @ B.T + layout.n_params * np.eye(layout.n_params)
        mean_us = _per_sample_us(lambda net=net: net.predict(X), X.shape[0])
        noise_var = np.full(3, 1e-6)  # [N·m²]
        std_us = _per_sample_us(lambda net=net, S=Sigma, s=noise_var: net.predict_std(X, S, s),
                                X.shape[0])
        print(f"{name} ({layout.n_params} parameters): mean {mean_us:.2f} µs/sample, "
              f"mean + std {std_us:.2f} µs/sample")


if __name__ == "__main__":
    main()
