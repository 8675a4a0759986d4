"""Cost per call of the online estimator from Python, in µs per call, and its first build.

    python benchmarks/bench_estimator.py [--calls 5000] [--rounds 5] [--cases phantom ...]

Cases: ``phantom`` (the NDOB alone), ``phantom+network`` (the learn folder of the shipped
sample logs, ``phantom-ctrl learn --config learn_phantom --log phantom_sample.csv --log
phantom_sample_bag``: the NDOB minus the fNN with its predictive std and domain check, as
docs/learn_from_logs.md runs it) and ``panda`` (the NDOB alone). Each case's first build and
update are timed (the first estimator of a kind in an install compiles its step, later
processes load it from Numba's cache; printed separately), then
``Estimator.update`` (checked inputs, an ``Estimate`` result) and ``update_into`` (the raw
buffer), with and without a given velocity, in ``--rounds`` rounds of ``--calls`` calls; the
range over the rounds is printed. The angles are the robot's home posture (the posture the
NDOB's default gain is derived at). Before that, ``--starts`` new Python processes per robot
case each import the package, build the estimator and call ``update`` once: the time from a
new process to its first update, on the cache the first of them leaves. Goals: the first
update ≤ 2 s after import on a warm cache; ≤ 20 µs per call on the PHANToM, ≤ 40 µs on the
Panda.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from phantom_ctrl.estimator import Estimator

ROBOTS = {
    "phantom": {"robot": {"name": "phantom"}, "estimate": {"mass_matrix": 0.001}},
    "panda": {"robot": {"name": "panda", "ee_frame": "panda_hand_tcp"},
              "estimate": {"mass_matrix": None}},
}
CASES = ("phantom", "phantom+network", "panda")


def _learned(folder: Path) -> Path:
    """The learn folder of the shipped sample logs (what docs/learn_from_logs.md writes)."""
    from phantom_ctrl.learn import learn_from_logs

    learn_from_logs("learn_phantom", ["phantom_sample.csv", "phantom_sample_bag"],
                    out=folder / "learned")
    return folder / "learned"


_START = """
import time
t0 = time.perf_counter()
import json, sys
import numpy as np
from phantom_ctrl.estimator import Estimator
from phantom_ctrl.model.home import home_posture
t1 = time.perf_counter()
est = Estimator.from_config(json.loads(sys.argv[1]))
est.update(0.0, home_posture(est.simulation.plant), np.zeros(est.n))
print(json.dumps([t1 - t0, time.perf_counter() - t1]))
"""


def starts(case: str, n: int) -> None:
    """Print, for ``n`` new processes, the import and the time from it to the first update."""
    cfg = json.dumps(dict(ROBOTS[case], observers=["ndob"]))
    for i in range(n):
        out = subprocess.run([sys.executable, "-c", _START, cfg], capture_output=True,
                             text=True, check=True).stdout
        t_import, t_first = json.loads(out.strip().splitlines()[-1])
        print(f"{case}: new process {i + 1}: import {t_import:.2f} s, then build and first "
              f"update {t_first:.2f} s")


def bench(case: str, calls: int, rounds: int, folder: Path) -> None:
    """Print the first build and the per-call costs for one case."""
    t_learn = time.perf_counter()
    learned = _learned(folder) if case == "phantom+network" else None
    t0 = time.perf_counter()
    if learned is not None:
        est = Estimator.load(learned)
    else:
        est = Estimator.from_config(dict(ROBOTS[case], observers=["ndob"]))
    from phantom_ctrl.model.home import home_posture

    q = np.ascontiguousarray(home_posture(est.simulation.plant))
    v, tau = np.zeros(est.n), np.zeros(est.n)
    est.update_into(q, tau, v)
    est.update_into(q, tau)
    print(f"{case}: build and first update {time.perf_counter() - t0:.1f} s (compiling the "
          f"step, or loading it from Numba's cache)" + (
              f", after learning the network in {t0 - t_learn:.1f} s" if learned else ""))
    for label, fn, args in (("update(t, q, tau, v)", est.update, (0.0, q, tau, v)),
                            ("update(t, q, tau)", est.update, (0.0, q, tau)),
                            ("update_into(q, tau, v)", est.update_into, (q, tau, v)),
                            ("update_into(q, tau)", est.update_into, (q, tau))):
        per_round = []
        for _ in range(rounds):
            t = time.perf_counter()
            for _ in range(calls):
                fn(*args)
            per_round.append(1e6 * (time.perf_counter() - t) / calls)
        lo, hi = min(per_round), max(per_round)
        print(f"  {label:<24} {lo:6.2f}–{hi:.2f} µs per call over {rounds} rounds of {calls} "
              f"({lo / 10:.1f}–{hi / 10:.1f} % of a 1 ms period)")


def main() -> None:
    """Run the benchmark for the chosen cases."""
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--calls", type=int, default=5000)
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--cases", nargs="+", choices=CASES, default=list(CASES))
    p.add_argument("--starts", type=int, default=3,
                   help="new processes per robot case timed to their first update")
    args = p.parse_args()
    for case in args.cases:
        if case in ROBOTS:
            starts(case, args.starts)
    with tempfile.TemporaryDirectory() as tmp:
        for case in args.cases:
            bench(case, args.calls, args.rounds, Path(tmp))


if __name__ == "__main__":
    main()
