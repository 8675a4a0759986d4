"""The first compiled run of a fresh install, and a later process that loads it from the cache.

For each robot (PHANToM, UR5, Panda) a new Python process builds and runs one 1 s
figure-eight run of the robot's shipped configuration (the one ``bench_robots.py`` times) on
an empty Numba cache — a temporary ``NUMBA_CACHE_DIR``, so the package's own cache is neither
used nor touched — which is what a fresh install does on its first compiled run: compile the
1 kHz loop, the rigid-body terms and their load-time check against Pinocchio. A second process
then runs the same on that cache (what every later process does). The wall time of each
process is printed, from its start (Python and the package imported) to the end of the run,
and under the first what it compiled (Numba's compile events, each entry with the callees it
compiled): where a first run's time goes.

Run: ``python benchmarks/bench_compile.py [--robots phantom ur5 panda] [--repeats 1] [--work]``.
It is not a timed test; the machine's other load changes the figures (best of ``--repeats``).
``--work`` adds a third process per robot, on another empty cache, that counts what the first
run compiles instead of timing it: the compiled functions, the statements Numba lowers to
LLVM IR, the LLVM instructions through the function passes (each function's own module) and
through the module passes and machine code (each function's module with its callees linked
in). The counts do not depend on the machine's load, so two versions compare on them when
the wall times are within the machine's noise.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
ROBOTS = ("phantom", "ur5", "panda")
#: what a compiled entry is for (the ones a first run compiles)
WHAT = {
    "run_periods": "the 1 kHz loop with its steps",
    "_terms_into": "the rigid-body terms, for their load-time check against Pinocchio",
    "_torque_batch": "the null-space posture torque, for the check of the gains",
    "_scale_batch": "the estimate's (1 − e) scaling",
}
_RUN = (
    "import sys; sys.path.insert(0, {here!r}); import bench_compile as c; c.listen(); "
    "import bench_robots as b; "
    "wall, K, runs, engine = b.time_config(b.single({robot!r}, 1.0), 1); "
    "assert engine == 'compiled', engine; c.report()"
)
_COMPILED: dict[str, float] = {}  # in the child: compiled entry → seconds (outermost only)


def listen() -> None:
    """In the child: time each compilation Numba does, by the entry that started it."""
    from numba.core import event

    stack: list[float] = []

    class Timer(event.Listener):
        def on_start(self, ev: event.Event) -> None:
            stack.append(time.perf_counter())

        def on_end(self, ev: event.Event) -> None:
            seconds = time.perf_counter() - stack.pop()
            if not stack:  # a callee's compilation counts in its caller's
                name = getattr(ev.data["dispatcher"].py_func, "__qualname__", "?")
                _COMPILED[name] = _COMPILED.get(name, 0.0) + seconds

    event.register("numba:compile", Timer())


_WORK = {"functions": 0, "statements": 0, "function_passes": 0, "machine_code": 0}


def count_work() -> None:
    """In the child: count what Numba compiles (see the module docstring), not time it."""
    from numba.core import codegen, lowering

    def size(module: Any) -> int:
        return sum(1 for f in module.functions if not f.is_declaration
                   for block in f.blocks for _ in block.instructions)

    library, lower = codegen.JITCodeLibrary, lowering.Lower
    functions, final, inst = (library._optimize_functions, library._optimize_final_module,
                              lower.lower_inst)

    def optimize_functions(self: Any, module: Any) -> Any:
        _WORK["function_passes"] += size(module)
        return functions(self, module)

    def optimize_final(self: Any) -> Any:
        _WORK["functions"] += 1
        _WORK["machine_code"] += size(self._final_module)
        return final(self)

    def lower_inst(self: Any, statement: Any) -> Any:
        _WORK["statements"] += 1
        return inst(self, statement)

    library._optimize_functions = optimize_functions
    library._optimize_final_module = optimize_final
    lower.lower_inst = lower_inst


def report() -> None:
    """In the child: the compilations, longest first, as one line the parent reads."""
    print("COMPILED " + json.dumps(sorted(_COMPILED.items(), key=lambda kv: -kv[1])))
    print("WORK " + json.dumps(_WORK))


def one_process(robot: str, cache: str, work: bool = False
                ) -> tuple[float, list[tuple[str, float]], dict[str, int]]:
    """Wall time [s] of a new process that runs ``robot`` once with the Numba cache ``cache``,
    what it compiled: (entry, seconds), longest first (none when the cache had it all), and
    with ``work`` the counts of :func:`count_work` (then the wall time includes counting)."""
    env = dict(os.environ, NUMBA_CACHE_DIR=cache)
    env.pop("NUMBA_DISABLE_JIT", None)
    code = _RUN.format(here=str(HERE), robot=robot)
    if work:
        code = code.replace("c.listen(); ", "c.listen(); c.count_work(); ")
    t0 = time.perf_counter()  # run from the cache folder: no package in the current folder
    run = subprocess.run([sys.executable, "-c", code], env=env, cwd=cache, check=True,
                         capture_output=True, text=True)
    wall = time.perf_counter() - t0
    lines = run.stdout.splitlines()
    line = next(x for x in lines if x.startswith("COMPILED "))
    counts = json.loads(next(x for x in lines if x.startswith("WORK ")).removeprefix("WORK "))
    return wall, [tuple(x) for x in json.loads(line.removeprefix("COMPILED "))], counts


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--robots", nargs="+", choices=ROBOTS, default=list(ROBOTS))
    p.add_argument("--repeats", type=int, default=1, help="fresh caches per robot (best of)")
    p.add_argument("--work", action="store_true",
                   help="also count what the first run compiles (one more process per robot)")
    a = p.parse_args()
    print("one 1 s figure-eight run per process; wall time of the process [s]")
    for robot in a.robots:
        first, cached, compiled = [], [], []
        for _ in range(a.repeats):
            with tempfile.TemporaryDirectory(prefix="numba-cache-") as cache:
                wall, what, _ = one_process(robot, cache)
                first.append(wall)
                compiled.append(what)
                cached.append(one_process(robot, cache)[0])
        best = int(np.argmin(first))
        print(f"{robot:8s} first compiled run (empty cache) {first[best]:6.1f} s"
              f"   next process (cache loaded) {min(cached):5.1f} s"
              + (f"   [all first runs: {', '.join(f'{t:.1f}' for t in first)} s]"
                 if a.repeats > 1 else ""))
        total = sum(t for _, t in compiled[best])
        print(f"         of which compiling {total:.1f} s: " + ", ".join(
            f"{name} {t:.1f} s" + (f" ({WHAT[name]})" if name in WHAT else "")
            for name, t in compiled[best][:4]))
        if a.work:
            with tempfile.TemporaryDirectory(prefix="numba-cache-") as cache:
                w = one_process(robot, cache, work=True)[2]
            print(f"         its work: {w['functions']} compiled functions, {w['statements']} "
                  f"statements lowered, {w['function_passes'] / 1e3:.1f} k LLVM instructions "
                  f"through the function passes, {w['machine_code'] / 1e3:.1f} k through the "
                  "module passes and machine code")
    print("targets: the first compiled run of a fresh install ≤ 15 s (PHANToM), ≤ 20 s (Panda)")


if __name__ == "__main__":
    main()
