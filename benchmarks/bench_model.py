"""Cost of RobotModel.terms (the simulator's hot path) and rneaInParallel vs a Python loop.

Run: ``python benchmarks/bench_model.py``. Prints figures; it is not a timed test.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from phantom_ctrl.model import RobotModel, load_phantom, load_robot


def per_call_us(fn: Callable[[], object], min_time: float = 0.3) -> float:
    """Median over 5 repeats of the mean wall time of one call [µs]."""
    fn()
    calls = 1
    while True:
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        if time.perf_counter() - t0 > min_time / 5:
            break
        calls *= 2
    runs = []
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        runs.append((time.perf_counter() - t0) / calls * 1e6)
    return float(np.median(runs))


def states(robot: RobotModel, B: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    lo, hi = np.maximum(robot.q_lower, -np.pi), np.minimum(robot.q_upper, np.pi)
    return rng.uniform(lo, hi, (B, robot.nv)), rng.uniform(-1, 1, (B, robot.nv))


def bench_terms(robots: dict[str, RobotModel]) -> None:
    print("RobotModel.terms(q, v) [µs per call]")
    print(f"{'robot':>8} {'B':>4} {'terms':>10} {'per state':>10} {'with C':>10}")
    for name, robot in robots.items():
        for B in (1, 64):
            Q, V = states(robot, B)
            t = per_call_us(lambda r=robot, q=Q, v=V: r.terms(q, v))
            tc = per_call_us(lambda r=robot, q=Q, v=V: r.terms(q, v, coriolis_matrix=True))
            print(f"{name:>8} {B:>4} {t:>10.1f} {t / B:>10.2f} {tc:>10.1f}")


def rnea_row(name: str, robot: RobotModel, B: int, threads: int) -> str:
    """One table row: rneaInParallel vs a loop of rnea over B tree states, and terms()."""
    model = robot.pin_model
    data, pool = model.createData(), pin.ModelPool(model, threads)
    Q, V = states(robot, B)
    Qt, Vt = np.asfortranarray((Q @ robot.G.T).T), np.asfortranarray((V @ robot.G.T).T)
    A, tau = np.zeros_like(Qt), np.zeros_like(Qt)

    def par() -> None:
        pin.rneaInParallel(min(threads, B), pool, Qt, Vt, A, tau)

    def loop() -> None:
        for b in range(B):
            tau[:, b] = pin.rnea(model, data, Qt[:, b], Vt[:, b], A[:, b])

    t_par, t_loop = per_call_us(par), per_call_us(loop)
    t_terms = per_call_us(lambda: robot.terms(Q, V))
    return f"{name:>8} {B:>4} {t_par:>10.1f} {t_loop:>10.1f} {t_terms:>10.1f}"


def bench_rnea_parallel(robots: dict[str, RobotModel], threads: int = 2) -> None:
    print(f"\nTree RNEA for B states [µs]: rneaInParallel ({threads} threads) vs a Python loop")
    print(f"{'robot':>8} {'B':>4} {'parallel':>10} {'loop':>10} {'terms':>10}")
    for name, robot in robots.items():
        for B in (1, 38, 64):
            print(rnea_row(name, robot, B, threads))


def core_pass(robot: RobotModel, data: pin.Data, Q: np.ndarray, V: np.ndarray, pool=None):
    """The per-state Pinocchio work of ``terms``; with a pool, nle and g via rneaInParallel."""
    model, G = robot.pin_model, robot.G
    fid, lwa = model.getFrameId(robot.ee_frame), pin.LOCAL_WORLD_ALIGNED
    Qt, Vt = Q @ G.T, V @ G.T
    B, nt = Qt.shape
    out = np.empty((B, nt, nt)), np.empty((B, 2, nt)), np.empty((B, 3, nt))
    for b in range(B):
        if pool is None:
            pin.computeAllTerms(model, data, Qt[b], Vt[b])
            out[1][b] = data.nle, data.g
        else:
            pin.crba(model, data, Qt[b], pin.Convention.WORLD)
            pin.forwardKinematics(model, data, Qt[b], Vt[b], np.zeros(nt))
        out[0][b] = data.M
        pin.updateFramePlacement(model, data, fid)
        pin.getFrameClassicalAcceleration(model, data, fid, lwa)
        out[2][b] = pin.getFrameJacobian(model, data, fid, lwa)[:3]
    if pool is not None:
        Q2 = np.asfortranarray(np.concatenate([Qt, Qt]).T)
        V2 = np.zeros((nt, 2 * B), order="F")
        V2[:, :B] = Vt.T
        tau = np.empty((nt, 2 * B), order="F")
        pin.rneaInParallel(min(2, B), pool, Q2, V2, np.zeros_like(V2), tau)
    return out


def bench_core(robots: dict[str, RobotModel]) -> None:
    print("\nPer-state Pinocchio work of terms() [µs]: computeAllTerms loop vs crba loop + ")
    print("rneaInParallel(2 threads) for nle and g (interleaved with serial Python work)")
    print(f"{'robot':>8} {'B':>4} {'loop':>10} {'parallel':>10}")
    for name, robot in robots.items():
        pool, data = pin.ModelPool(robot.pin_model, 2), robot.pin_model.createData()
        for B in (1, 38, 64):
            Q, V = states(robot, B)
            t_loop = per_call_us(lambda r=robot, d=data, Q=Q, V=V: core_pass(r, d, Q, V))
            t_par = per_call_us(lambda r=robot, d=data, Q=Q, V=V, p=pool: core_pass(r, d, Q, V, p))
            print(f"{name:>8} {B:>4} {t_loop:>10.1f} {t_par:>10.1f}")


def main() -> None:
    robots = {"phantom": load_phantom(), "ur5": load_robot("ur5"), "panda": load_robot("panda")}
    bench_terms(robots)
    bench_rnea_parallel(robots)
    bench_core(robots)


if __name__ == "__main__":
    main()
