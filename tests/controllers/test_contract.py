"""The controller contract: a law registered after import runs compiled, as it runs in Python."""

from __future__ import annotations

from collections import namedtuple
from dataclasses import replace

import numpy as np
import pytest
from numba import njit

from phantom_ctrl.controllers.base import compiled_law, is_compiled, run_law
from phantom_ctrl.sim.build import build
from phantom_ctrl.sim.config import SimConfig
from phantom_ctrl.sim.core import kernel

# A joint-space PD law about the start posture, τ = K (q_home − q) − D q̇ + ĝ, written in a
# test after the package was imported: one model, one data, one step.
JointPDModel = namedtuple("JointPDModel", "K D")
JointPDData = namedtuple("JointPDData", "err")


@compiled_law(JointPDModel, lambda model, n: JointPDData(np.empty(n)))
@njit(_nrt=False)
def joint_pd_step(model, data, inp, tau):  # pragma: no cover - compiled
    for i in range(tau.shape[0]):
        data.err[i] = inp.home[i] - inp.q[i]
        tau[i] = model.K * data.err[i] - model.D * inp.v[i] + inp.g[i]


class JointPD:
    def reset(self, state0):  # the posture target: the runs' start (as the loop's home)
        self.home = np.atleast_2d(state0.q).copy()

    def compiled_law(self, n):
        return JointPDModel(2.0, 0.5)  # [N·m/rad], [N·m·s/rad]

    def compute(self, state, reference, terms):
        return run_law(self.compiled_law(terms.Cv.shape[1]), state, reference, terms,
                       self.home)


TAU_D = np.array([1e-3, -2e-3, 5e-4])  # a constant external joint torque [N·m]


def _run(engine: str):
    cfg = SimConfig.model_validate({
        "sim": {"duration": 3.0, "engine": engine, "log_every": 50},
        "estimate": {"model_error": 0.0, "mass_matrix": None}, "friction": {"enabled": False},
        "observers": [], "compensation": {"source": "none"},
        "trajectory": {"type": "setpoint"},
        "disturbances": [{"type": "joint_torque", "torque": TAU_D.tolist()}]})
    built = build(cfg)
    sim = replace(built.simulation, controller=JointPD())
    return sim.run(built.q0, built.v0)


def test_a_law_registered_after_import_runs_compiled_and_matches_python():
    assert is_compiled(JointPD().compiled_law(3))
    compiled, numpy = _run("compiled"), _run("numpy")
    assert compiled.metadata["engine"] == "compiled" and numpy.metadata["engine"] == "numpy"
    for name in ("q", "v", "tau_cmd"):
        scale = np.abs(numpy[name]).max()
        assert np.abs(compiled[name] - numpy[name]).max() <= 1e-10 * scale, name
    # a law defined outside the package stays off the package loop's on-disk cache (its index
    # would name a class other processes cannot import)
    assert not any("JointPDModel" in str(sig) for sig in kernel.run_periods.signatures)
    # physics: gravity cancelled exactly, the spring settles where K δq = τ_d
    q = compiled["q"][:, 0]
    np.testing.assert_allclose(q[-1] - q[0], TAU_D / 2.0, rtol=1e-3)


def test_a_law_without_a_registered_step_is_named():
    Unregistered = namedtuple("Unregistered", "K")

    class Other(JointPD):
        def compiled_law(self, n):
            return Unregistered(1.0)

    cfg = SimConfig.model_validate({"sim": {"duration": 0.01, "engine": "compiled"}})
    built = build(cfg)
    sim = replace(built.simulation, controller=Other())
    with pytest.raises(Exception, match="no compiled step is registered for its law Unregistered"):
        sim.run(built.q0, built.v0)
