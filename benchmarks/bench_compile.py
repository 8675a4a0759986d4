"""The first compiled run of a fresh install, and a later process that loads it from the cache.

For each robot (PHANToM, UR5, Panda) a new Python process builds and runs one 1 s
figure-eight run of the robot's shipped configuration (the one ``bench_robots.py`` times) on
an empty Numba cache — a temporary ``NUMBA_CACHE_DIR``, so the package's own cache is neither
used nor touched — which is what a fresh install does on its first compiled run: compile the
1 kHz loop, the rigid-body terms and their load-time check against Pinocchio. A second process
then runs the same on that cache (what every later process does). The wall time of each
process is printed, from its start (Python and the package imported) to the end of the run.

Run: ``python benchmarks/bench_compile.py [--robots phantom ur5 panda] [--repeats 1]``.
It is not a timed test; the machine's other load changes the figures (best of ``--repeats``).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROBOTS = ("phantom", "ur5", "panda")
_RUN = (
    "import sys; sys.path.insert(0, {here!r}); import bench_robots as b; "
    "wall, K, runs, engine = b.time_config(b.single({robot!r}, 1.0), 1); "
    "assert engine == 'compiled', engine"
)


def one_process(robot: str, cache: str) -> float:
    """Wall time [s] of a new process that runs ``robot`` once with the Numba cache ``cache``."""
    env = dict(os.environ, NUMBA_CACHE_DIR=cache)
    env.pop("NUMBA_DISABLE_JIT", None)
    code = _RUN.format(here=str(HERE), robot=robot)
    t0 = time.perf_counter()  # run from the cache folder: no package in the current folder
    subprocess.run([sys.executable, "-c", code], env=env, cwd=cache, check=True)
    return time.perf_counter() - t0


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--robots", nargs="+", choices=ROBOTS, default=list(ROBOTS))
    p.add_argument("--repeats", type=int, default=1, help="fresh caches per robot (best of)")
    a = p.parse_args()
    print("one 1 s figure-eight run per process; wall time of the process [s]")
    for robot in a.robots:
        first, cached = [], []
        for _ in range(a.repeats):
            with tempfile.TemporaryDirectory(prefix="numba-cache-") as cache:
                first.append(one_process(robot, cache))
                cached.append(one_process(robot, cache))
        print(f"{robot:8s} first compiled run (empty cache) {min(first):6.1f} s"
              f"   next process (cache loaded) {min(cached):5.1f} s"
              + (f"   [all first runs: {', '.join(f'{t:.1f}' for t in first)} s]"
                 if a.repeats > 1 else ""))
    print("target: the first compiled run of a fresh install ≤ 30 s")


if __name__ == "__main__":
    main()
