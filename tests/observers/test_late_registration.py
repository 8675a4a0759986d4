"""An observer registered after the package (and its compiled loop) was imported runs compiled."""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit

from phantom_ctrl.observers import base
from phantom_ctrl.observers.base import register
from phantom_ctrl.observers.gmo import GeneralizedMomentumObserver, GMOState, gmo_step
from phantom_ctrl.sim.core import kernel
from phantom_ctrl.sim.run import simulate


@njit(_nrt=False)
def twin_update(row, ob, st, b, inp, ws, wm):  # pragma: no cover - compiled
    gmo_step(ob.tw_a, GMOState(st.tw_M[b], st.tw_v[b]), inp, st.hat[row, b], ws, wm)


class TwinGMO(GeneralizedMomentumObserver):
    """The GMO's equations under a new name, with fields of its own (its compiled form)."""

    compiled_update = staticmethod(twin_update)

    @staticmethod
    def compiled_absent(n):
        return dict(tw_a=np.zeros(n))

    def compiled_parameters(self, A0, M0, const, dt):
        return dict(tw_a=self.discrete_pole(dt))

    @staticmethod
    def compiled_state(q, v, M0, params):
        return dict(tw_v=v.copy(), tw_M=M0.copy())


@pytest.fixture()
def twin():
    """TwinGMO registered for one test (the registry is left as it was)."""
    register("twin_gmo")(TwinGMO)
    yield
    del base._REGISTRY["twin_gmo"]


def test_an_observer_registered_after_import_runs_compiled_beside_the_builtin_ones(twin):
    cfg = {"sim": {"duration": 0.5}, "observers": ["gmo", "twin_gmo", "ndob"],
           "compensation": {"observer": "twin_gmo"},
           "disturbances": [{"type": "fourier_force", "scale": 0.5}]}
    a = simulate(dict(cfg, sim=dict(cfg["sim"], engine="compiled")))
    b = simulate(dict(cfg, sim=dict(cfg["sim"], engine="numpy")))
    assert (a.metadata["engine"], b.metadata["engine"]) == ("compiled", "numpy")
    # the same equations as the GMO: the same estimate, to the bit, in the compiled loop
    np.testing.assert_array_equal(a["tau_hat_twin_gmo"], a["tau_hat_gmo"])
    assert np.abs(a["tau_hat_twin_gmo"]).max() > 1e-4  # [N·m]: it sees the force
    for name in ("q", "tau_cmd", "tau_hat_twin_gmo", "tau_hat_ndob"):
        scale = np.abs(b[name]).max()
        assert np.abs(a[name] - b[name]).max() <= 1e-10 * scale, name
    # its loop is compiled in this process, off the package's on-disk cache
    assert not any("tw_a" in str(sig) for sig in kernel.run_periods.signatures)
