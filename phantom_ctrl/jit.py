"""How the package's compiled kernels are optimised: LLVM level 1 while they compile.

Numba optimises every compiled function at LLVM level 3 by default (``NUMBA_OPT``). The
package's kernels — the 1 kHz loop, the rigid-body algorithms, the estimator's step — are
scalar loops over arrays of a few joints; level 3's extra work (more inlining, loop
unrolling, vectorisers, repeated simplification passes over one very large inlined loop)
does not make them faster, but it is most of their first compilation. Measured on the Panda's
loop (``benchmarks/bench_robots.py``): the first compilation on an empty Numba cache
takes about a quarter less at level 1, and a period runs as fast (within the run-to-run
spread of the benchmark).

:func:`compile_level` sets the level for the compilations done inside it and restores it
afterwards, holding Numba's compiler lock so that no other thread compiles at the changed
level meanwhile. It is used only around the first call of a kernel (a call that compiles,
or loads the compiled code from Numba's on-disk cache): a cached kernel keeps the level it
was compiled with. When the user sets ``NUMBA_OPT`` in the environment, that level is
used everywhere and this does nothing.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["KERNEL_LEVEL", "compile_level"]

#: The LLVM optimisation level of the package's kernels.
KERNEL_LEVEL = 1


@contextmanager
def compile_level(level: int = KERNEL_LEVEL) -> Iterator[None]:
    """Numba compiles at LLVM optimisation ``level`` (0–3) inside the block."""
    if "NUMBA_OPT" in os.environ:
        yield
        return
    from numba.core import config
    from numba.core.compiler_lock import global_compiler_lock

    with global_compiler_lock:
        before = config.OPT
        config.OPT = config._OptLevel(level)
        try:
            yield
        finally:
            config.OPT = before
