"""The kernels' compile settings: set inside the block only, restored; the user's choice wins."""

import numpy as np
import pytest
from numba import njit
from numba.core import config

from phantom_ctrl.jit import KERNEL_LEVEL, compile_level


def test_level_applies_inside_the_block_and_is_restored(monkeypatch):
    monkeypatch.delenv("NUMBA_OPT", raising=False)
    before = int(config.OPT)
    with compile_level():
        assert int(config.OPT) == KERNEL_LEVEL
    assert int(config.OPT) == before
    with pytest.raises(RuntimeError), compile_level(0):
        assert int(config.OPT) == 0
        raise RuntimeError("a failing compilation")
    assert int(config.OPT) == before


def test_vectorisers_are_off_inside_the_block_unless_the_user_set_them(monkeypatch):
    for name in ("NUMBA_OPT", "NUMBA_LOOP_VECTORIZE", "NUMBA_SLP_VECTORIZE"):
        monkeypatch.delenv(name, raising=False)
    before = config.LOOP_VECTORIZE, config.SLP_VECTORIZE
    with compile_level():
        assert not config.LOOP_VECTORIZE and not config.SLP_VECTORIZE
    assert (config.LOOP_VECTORIZE, config.SLP_VECTORIZE) == before
    monkeypatch.setenv("NUMBA_SLP_VECTORIZE", "1")
    with compile_level():
        assert not config.LOOP_VECTORIZE and config.SLP_VECTORIZE == before[1]


def test_the_users_numba_opt_is_left_alone(monkeypatch):
    monkeypatch.setenv("NUMBA_OPT", "3")
    before = config.OPT
    with compile_level(0):
        assert config.OPT is before


def test_a_kernel_compiled_inside_gives_the_same_result():
    @njit
    def damped_sum(x, a):  # a small loop with a carried dependency
        s = 0.0
        for v in x:
            s = a * s + v
        return s

    x = np.random.default_rng(0).normal(size=257)
    with compile_level():
        got = damped_sum(x, 0.9)
    want = 0.0
    for v in x:
        want = 0.9 * want + v
    assert got == pytest.approx(want, rel=1e-12)


@pytest.mark.skipif(config.DISABLE_JIT, reason="nothing is compiled with the JIT disabled")
def test_a_package_kernel_compiles_at_the_kernel_level_wherever_its_first_call_comes_from(
        monkeypatch):
    from numba.core import event

    from phantom_ctrl import jit

    monkeypatch.delenv("NUMBA_OPT", raising=False)
    before, seen = int(config.OPT), {}

    class Levels(event.Listener):
        def on_start(self, ev):
            seen[ev.data["dispatcher"].py_func.__name__] = (int(config.OPT),
                                                            config.LOOP_VECTORIZE)

        def on_end(self, ev):
            pass

    def plain(x):
        return x + 1.0

    def wide(x):
        return x * 2.0

    def caller(x):
        return inner(x) + 1.0

    def callee(x):
        return x - 1.0

    inner = jit.njit(callee)
    kernels = (jit.njit(plain), jit.njit(cache=False, level=None)(wide), njit(caller))
    with event.install_listener("numba:compile", Levels()):
        assert [k(1.0) for k in kernels] == [2.0, 2.0, 1.0]
    assert seen["plain"] == (KERNEL_LEVEL, False)
    assert seen["wide"][0] == before  # Numba's own level (``level=None``)
    assert seen["callee"] == (KERNEL_LEVEL, False)  # called first from Numba's own njit
    assert seen["caller"][0] == before and int(config.OPT) == before


def test_flag_is_true_or_none_so_that_numba_can_drop_the_off_case():
    import numba

    from phantom_ctrl.jit import flag

    assert flag(True) is True and flag(False) is None

    @numba.njit
    def pick(x):
        if x is not None:
            return x + 1  # would not type for a None x unless the branch were dropped
        return 0

    assert pick(flag(False)) == 0 and pick(flag(True)) == 2


def test_the_packages_cached_code_is_stamped_with_every_package_file(tmp_path):
    """A compiled function holds the code of the steps it calls from other modules: its cache
    entry is fresh only while none of the package's files changed (not only its own file)."""
    from phantom_ctrl.jit import _PackageLocator, package_stamp, tree_stamp
    from phantom_ctrl.sim.core import kernel

    locator = kernel.run_periods._cache._impl.locator
    assert isinstance(locator, _PackageLocator)
    assert locator.get_source_stamp()[1] == package_stamp()
    # the stamp follows any file of the tree, in any subfolder
    (tmp_path / "sub").mkdir()
    (tmp_path / "a.py").write_text("x = 1\n")
    (tmp_path / "sub" / "b.py").write_text("y = 2\n")
    before = tree_stamp(tmp_path)
    assert tree_stamp(tmp_path) == before
    (tmp_path / "sub" / "b.py").write_text("y = 3\n")
    assert tree_stamp(tmp_path) != before
    # a function outside the package keeps Numba's own locator
    f = njit(cache=True)(lambda x: x + 1)
    assert not isinstance(f._cache._impl.locator, _PackageLocator)


def test_cache_files_carry_the_package_stamp_and_other_stamps_are_removed(tmp_path):
    """An index written by another version of the package (whose classes may have moved) is
    never opened: its name differs; and such files go when the folder is next written."""
    from phantom_ctrl.jit import _remove_other_stamps, package_stamp
    from phantom_ctrl.sim.core import kernel

    stamp = package_stamp()[:12]
    index = kernel.run_periods._cache._cache_file._index_name
    assert f"-pc{stamp}.py" in index
    base = "kernel.run_periods-552"
    ours = [f"{base}-pc{stamp}.py311.nbi", f"{base}-pc{stamp}.py311.1.nbc"]
    other = [f"{base}-pc0123456789ab.py311.nbi", f"{base}.py311.nbi", f"{base}.py311.3.nbc"]
    for name in ours + other + ["kernel.cpython-311.pyc"]:
        (tmp_path / name).write_bytes(b"x")
    _remove_other_stamps(tmp_path, stamp)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(ours + ["kernel.cpython-311.pyc"])


def test_a_package_kernel_that_cannot_be_cached_is_a_warning_not_a_crash():
    """Numba names the source file of a function it cannot cache (dynamic globals, which
    ``NUMBA_OPT=0`` gives some kernels): the package's locator answers for the inner one."""
    from types import SimpleNamespace

    from numba.core.errors import NumbaWarning

    from phantom_ctrl.jit import _PackageLocator
    from phantom_ctrl.sim.core import kernel

    impl = kernel.run_periods._cache._impl
    assert isinstance(impl.locator, _PackageLocator)
    cres = SimpleNamespace(lifted=(), library=SimpleNamespace(has_dynamic_globals=True),
                           fndesc=SimpleNamespace(qualname="run_periods"))
    with pytest.warns(NumbaWarning, match="Cannot cache compiled function"):
        assert impl.check_cachable(cres) is False
    assert impl.locator._py_file == kernel.__file__
