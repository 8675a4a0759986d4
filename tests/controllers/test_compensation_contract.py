"""The compensation's compiled contract: what the loop subtracts is named by the compensator."""

import dataclasses

import numpy as np
import pytest

from phantom_ctrl.controllers.compensation import CompiledSource, ObserverCompensation
from phantom_ctrl.errors import ConfigError
from phantom_ctrl.sim.build import build
from phantom_ctrl.sim.config import parse_config

CFG = {"sim": {"duration": 0.3}, "observers": ["ndob"],
       "compensation": {"source": "observer", "observer": "ndob"}}


class FirstObserver:
    """Subtracts the first observer's estimate, written outside the package."""

    def torque(self, state, terms, estimates):
        return next(iter(estimates.values()))

    def compiled_source(self, observers):
        return CompiledSource(observer=0)


class PythonOnly(FirstObserver):
    """The same torque without a compiled form (its compiled_source is removed)."""

    compiled_source = None


class DoubledObserver(ObserverCompensation):
    """Its torque changed, its compiled source inherited: it must not run compiled."""

    def torque(self, state, terms, estimates):
        return 2.0 * super().torque(state, terms, estimates)


def _run(compensation, engine):
    b = build(parse_config(CFG))
    sim = dataclasses.replace(b.simulation, compensation=compensation,
                              settings=b.simulation.settings.model_copy(update={"engine": engine}))
    return sim.run(b.q0, b.v0)


def test_a_users_compensator_runs_compiled_as_the_builtin_one():
    ours, builtin = _run(FirstObserver(), "auto"), _run(ObserverCompensation("ndob"), "numpy")
    assert ours.metadata["engine"] == "compiled"
    for name in builtin.signals:
        scale = max(np.abs(builtin[name]).max(), 1e-12)
        np.testing.assert_allclose(ours[name], builtin[name], rtol=0, atol=1e-9 * scale,
                                   err_msg=name)


def test_without_a_compiled_source_it_runs_on_numpy_or_is_named():
    assert _run(PythonOnly(), "auto").metadata["engine"] == "numpy"
    with pytest.raises(ConfigError, match="compensation PythonOnly is not compiled"):
        _run(PythonOnly(), "compiled")
    assert _run(DoubledObserver("ndob"), "auto").metadata["engine"] == "numpy"
    with pytest.raises(ConfigError, match="'gmo' is not among the run's observers"):
        _run(ObserverCompensation("gmo"), "compiled")
