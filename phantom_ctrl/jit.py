"""How the package's compiled kernels are optimised and cached: LLVM level 1, no vectorisers.

Numba optimises every compiled function at LLVM level 3 by default (``NUMBA_OPT``), with
LLVM's loop and SLP vectorisers on at every level. The package's kernels — the 1 kHz loop,
the rigid-body algorithms, the estimator's step — are scalar loops over arrays of a few
joints; level 3's extra work (more inlining, loop unrolling, repeated simplification passes
over one very large inlined loop) does not make them faster, but it is most of their first
compilation: at level 1 the first compilation on an empty Numba cache is shorter and a
period runs as fast. The vectorisers turn each loop over n ≤ 7 joints into 8-wide vector
code with run-time overlap checks that never runs for such n; without them the first
compilation is shorter again and a period as fast. docs/design.md §6 has what this measured
(``benchmarks/bench_robots.py``, ``benchmarks/bench_compile.py``).

:func:`compile_level` sets the level and switches the vectorisers off for the compilations
done inside it and restores both afterwards, holding Numba's compiler lock so that no other
thread compiles with the changed settings meanwhile. The package's :func:`njit` compiles
every kernel inside it, wherever its first call comes from (the loop, the NumPy engine's
batch steps, the checks before the first period; docs/design.md §6 has what it measured);
the training's Gram kernels, wide loops over thousands of rows, keep Numba's level 3 and
vectorisers (``level=None``). A cached kernel keeps the settings it was compiled with.
When the user sets ``NUMBA_OPT`` in the environment, that level and Numba's vectorisers
are used everywhere and this does nothing; ``NUMBA_LOOP_VECTORIZE`` /
``NUMBA_SLP_VECTORIZE`` in the environment keep their vectoriser as set.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import os
import re
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numba
from numba.core import caching

__all__ = [
    "KERNEL_LEVEL", "compile_level", "compiled_entry", "define", "flag", "njit", "package_stamp",
    "tree_stamp",
]

_PACKAGE = Path(__file__).resolve().parent


@functools.cache
def package_stamp() -> str:
    """A hash of the contents of every Python file of the package (once per process).

    The freshness stamp of the package's compiled code in Numba's on-disk cache. Numba
    stamps a cached function with its own source file only, but a compiled function holds the
    code of every compiled function it calls, in whichever module: a step edited in
    ``controllers/`` would otherwise leave the cached 1 kHz loop (``sim/core/kernel.py``)
    running the old step. With the package's stamp, any edit of the package recompiles its
    cached code.
    """
    return tree_stamp(_PACKAGE)


def tree_stamp(root: Path) -> str:
    """A hash of the names and contents of every ``*.py`` file below ``root``."""
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(str(path.relative_to(root)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


#: How a cache file of the package names its package stamp (see :class:`_PackageLocator`).
_STAMP_TAG = re.compile(r"-pc([0-9a-f]{12})\.py\d")
_SWEPT: set[str] = set()  # cache folders cleared of other stamps' files by this process


class _PackageLocator(caching._CacheLocator):
    """Numba's own cache locator for a package file, with :func:`package_stamp` added.

    The stamp is part of the source stamp (checked when an index is read) and of the cache
    files' names: Numba unpickles an index, with the classes of its signatures, before it
    compares the stamp, so an index written by another version of the package — whose classes
    may have moved or gone — is never opened. Files of another stamp in the same folder are
    removed when this process first writes there (a stale cache costs only disk space).
    """

    def __init__(self, inner: Any):
        self._inner = inner

    def __getattr__(self, name: str) -> Any:
        if name == "_inner":  # (not set yet)
            raise AttributeError(name)
        # what Numba reads of its own locator beside the interface (``_py_file`` in the
        # warning that a function cannot be cached) comes from the inner one
        return getattr(self._inner, name)

    def ensure_cache_path(self) -> None:
        self._inner.ensure_cache_path()
        folder = self.get_cache_path()
        if folder not in _SWEPT:
            _SWEPT.add(folder)
            _remove_other_stamps(Path(folder), package_stamp()[:12])

    def get_cache_path(self) -> str:
        return str(self._inner.get_cache_path())

    def get_source_stamp(self) -> Any:
        return self._inner.get_source_stamp(), package_stamp()

    def get_disambiguator(self) -> str:
        return f"{self._inner.get_disambiguator()}-pc{package_stamp()[:12]}"

    @classmethod
    def from_function(cls, py_func: Any, py_file: str) -> Any:
        if not Path(py_file).resolve().is_relative_to(_PACKAGE):
            return None
        for other in caching.CacheImpl._locator_classes:
            inner = None if other is cls else other.from_function(py_func, py_file)
            if inner is not None:
                return cls(inner)
        return None


def _remove_other_stamps(folder: Path, stamp: str) -> None:
    """Delete the cache files in ``folder`` that carry no package stamp or another one."""
    for path in folder.glob("*.nb[ic]"):
        tag = _STAMP_TAG.search(path.name)
        if tag is None or tag.group(1) != stamp:
            with contextlib.suppress(OSError):  # (another process may have removed it)
                path.unlink()


if _PackageLocator not in caching.CacheImpl._locator_classes:  # (the package's files only)
    caching.CacheImpl._locator_classes.insert(0, _PackageLocator)

#: The LLVM optimisation level of the package's kernels.
KERNEL_LEVEL = 1


@contextmanager
def compile_level(level: int = KERNEL_LEVEL) -> Iterator[None]:
    """Numba compiles at LLVM optimisation ``level`` (0–3), vectorisers off, inside the block."""
    if "NUMBA_OPT" in os.environ:
        yield
        return
    from numba.core import config
    from numba.core.compiler_lock import global_compiler_lock

    with global_compiler_lock:
        before = config.OPT, config.LOOP_VECTORIZE, config.SLP_VECTORIZE
        config.OPT = config._OptLevel(level)
        if "NUMBA_LOOP_VECTORIZE" not in os.environ:
            config.LOOP_VECTORIZE = False
        if "NUMBA_SLP_VECTORIZE" not in os.environ:
            config.SLP_VECTORIZE = False
        try:
            yield
        finally:
            config.OPT, config.LOOP_VECTORIZE, config.SLP_VECTORIZE = before


def njit(*args: Any, **options: Any) -> Any:
    """``numba.njit``, with every compilation of the function at LLVM ``level`` (0–3, an option).

    The package's kernels are scalar loops over a few joints (the 1 kHz loop and its steps,
    the NumPy engine's batch steps, the checks before the first period): compiled inside
    :func:`compile_level` wherever their first call comes from, as a callee of another
    kernel too. ``level=None`` keeps Numba's own settings (level 3 and its vectorisers) for
    a kernel whose wide loops gain from them (the training's Gram products); compiled as
    another kernel's callee, such a kernel takes that kernel's level. With the JIT disabled
    the plain function.
    """
    level = options.pop("level", KERNEL_LEVEL)
    if args and callable(args[0]) and not options:  # @njit
        return _at_level(numba.njit(args[0]), level)
    decorate = numba.njit(*args, **options)
    return lambda func: _at_level(decorate(func), level)


def _at_level(dispatcher: Any, level: int | None) -> Any:
    compile_ = getattr(dispatcher, "compile", None)
    if level is None or compile_ is None:  # (the JIT disabled: a Python function)
        return dispatcher

    @functools.wraps(compile_)
    def compile(sig: Any) -> Any:
        existing = dispatcher.overloads.get(tuple(sig)) if isinstance(sig, tuple) else None
        if existing is not None:  # (every call site's typing asks again: nothing to set)
            return existing.entry_point
        with compile_level(level):
            return compile_(sig)

    dispatcher.compile = compile
    return dispatcher


def flag(on: bool) -> bool | None:
    """A switch for compiled code: True, or None when off.

    Numba keeps both branches of a plain bool, but a step that dispatches on the type of its
    switch (or tests ``if x is not None`` on its own argument x) drops the code of the case a
    run does not have: a kernel field given as ``flag(...)`` compiles only the case it has
    (docs/design.md, component anatomy).
    """
    return True if on else None


def define(name: str, params: str, body: str, namespace: dict[str, Any]) -> Any:
    """``def name(params): body``, with the globals ``namespace``: the package's one code generator.

    Numba's inliner and its overloads take functions with a fixed list of named positional
    arguments (no ``*args``), and two kernel helpers need such functions whose arguments or
    calls are known only at run time: a step that does nothing (or runs a stand-in) for an
    absent bundle (:func:`phantom_ctrl.sim.core.kernel._unless`, with the step's own argument
    names) and one flat call per observer a run has
    (:func:`phantom_ctrl.sim.core.kernel_observers._sequence`).
    They are written here and nowhere else; ``body`` is the function's indented body.
    """
    if not name.isidentifier() or not all(p.strip().isidentifier() for p in params.split(",")):
        raise ValueError(f"not a function signature: {name}({params})")
    scope = dict(namespace)
    exec(f"def {name}({params}):\n{body}", scope)  # noqa: S102 - the one documented place
    return scope[name]


def compiled_entry(dispatcher: Any, args: tuple) -> Any:
    """The compiled version of ``dispatcher`` for the types of ``args``, to call directly.

    A call through the dispatcher first resolves the arguments' types (for a structure
    passed by reference, in Python: a large part of the online estimator's call,
    ``benchmarks/bench_estimator.py`` measures it); the compiled version takes arguments of
    exactly these types and skips that. It does not check them: an array of another dtype,
    layout or number of dimensions is read as if it had these, so only a caller that has
    converted its inputs to exactly these types may call it (``Estimator.update``;
    ``update_into`` calls the dispatcher). The dispatcher itself when it has no such version
    (not compiled for these types yet, or the JIT disabled: then it is the plain function).
    """
    from numba import typeof

    overloads = getattr(dispatcher, "overloads", None)
    if overloads is None:
        return dispatcher
    compiled = overloads.get(tuple(typeof(a) for a in args))
    return dispatcher if compiled is None else compiled.entry_point
