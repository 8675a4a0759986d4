"""The compiled loop's disturbance contract: a disturbance written outside the package runs
compiled through its ``lowered`` form, and one whose ``apply`` changed without it does not."""

import dataclasses

import numpy as np
import pytest

from phantom_ctrl.disturbances import Effect
from phantom_ctrl.disturbances.base import CompiledDisturbance, Lowered, lowers
from phantom_ctrl.errors import ConfigError
from phantom_ctrl.sim.build import build
from phantom_ctrl.sim.config import parse_config

CFG = {"sim": {"duration": 0.3}, "observers": ["ndob"]}


class SteadyPush:
    """A constant end-effector force [N], written as a user would: apply and its compiled form."""

    external = True

    def __init__(self, force):
        self.force = np.asarray(force, dtype=float)

    def reset(self, rng):
        pass

    def apply(self, t, q, v, terms):
        F = np.broadcast_to(self.force, (q.shape[0], 3))
        return Effect(np.einsum("bji,bj->bi", terms.J, F), F)

    def lowered(self, context):
        return Lowered("task_force", np.broadcast_to(self.force, (context.ts.size, 1, 3)).copy())


class HarderPush(SteadyPush):
    """Its apply changed, its compiled form inherited: it must not run compiled."""

    def apply(self, t, q, v, terms):
        effect = super().apply(t, q, v, terms)
        return Effect(2.0 * effect.tau, 2.0 * effect.force_task)


def _run(disturbance, engine):
    b = build(parse_config(CFG))
    sim = dataclasses.replace(b.simulation, disturbances=(disturbance,),
                              settings=b.simulation.settings.model_copy(update={"engine": engine}))
    return sim.run(b.q0, b.v0)


def test_a_users_disturbance_runs_compiled_as_on_the_numpy_engine():
    push = SteadyPush([0.5, -0.2, 1.0])
    assert isinstance(push, CompiledDisturbance) and lowers(push)
    auto, numpy_log = _run(push, "auto"), _run(push, "numpy")
    assert auto.metadata["engine"] == "compiled" and numpy_log.metadata["engine"] == "numpy"
    np.testing.assert_allclose(auto["F_ext"][:, 0], np.broadcast_to(push.force, (len(auto.t), 3)))
    for name in numpy_log.signals:
        scale = max(np.abs(numpy_log[name]).max(), 1e-12)
        np.testing.assert_allclose(auto[name], numpy_log[name], rtol=0, atol=1e-9 * scale,
                                   err_msg=name)


def test_a_changed_apply_without_its_compiled_form_runs_on_numpy():
    push = HarderPush([0.5, -0.2, 1.0])
    assert not lowers(push)
    assert _run(push, "auto").metadata["engine"] == "numpy"
    with pytest.raises(ConfigError, match="HarderPush is not compiled"):
        _run(push, "compiled")
