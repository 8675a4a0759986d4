"""Default joint friction: Table I on the PHANToM, scaled to the effort limits elsewhere."""

from __future__ import annotations

import numpy as np

from phantom_ctrl.model.friction import FrictionCfg, StribeckFriction
from phantom_ctrl.model.friction_defaults import COULOMB_SHARE, default_friction
from phantom_ctrl.model.loading import load_phantom, load_robot
from phantom_ctrl.sim.build_sources import build_friction


def test_the_phantom_default_is_table_i():
    table = StribeckFriction.phantom()
    values = default_friction(load_phantom())
    for key in ("Fc", "Fs", "Fv", "vs"):
        assert np.array_equal(values[key], getattr(table, key))
    built = build_friction(FrictionCfg(), load_phantom())
    assert built.smooth_velocity is None  # the sign, as Eq. (5)


def test_another_arm_runs_without_a_friction_section_and_its_own_list_wins():
    ur5 = load_robot("ur5")
    built = build_friction(FrictionCfg(), ur5)  # no values: no error any more
    np.testing.assert_allclose(built.Fc, COULOMB_SHARE * np.asarray(ur5.effort_limit))
    assert np.all(built.Fs > built.Fc) and built.smooth_velocity == 0.05
    own = build_friction(FrictionCfg(Fc=[0.3] * 6, Fs=[0.4] * 6, Fv=[0.2] * 6,
                                     vs=[0.01] * 6), ur5)
    assert np.all(own.Fc == 0.3) and own.smooth_velocity is None  # all given: as given
