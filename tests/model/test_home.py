"""The default home posture: listed per robot, otherwise the best-conditioned candidate."""

from __future__ import annotations

import numpy as np
import pytest

from phantom_ctrl.model.conditioning import weakest_singular_value
from phantom_ctrl.model.home import HOME_POSTURES, home_posture, middle_posture
from phantom_ctrl.model.loading import load_phantom, load_robot


@pytest.fixture(scope="module")
def kinova_ee():
    return load_robot("kinova", ee_frame="j2s6s200_end_effector")


def test_the_listed_postures_are_kept_bit_for_bit():
    assert np.array_equal(home_posture(load_phantom("analytic")), np.zeros(3))
    ur5 = load_robot("ur5")
    assert np.array_equal(home_posture(ur5), np.array(HOME_POSTURES["ur5"]))
    assert home_posture(ur5) is not home_posture(ur5)  # a fresh array each call


def test_an_unlisted_arm_starts_conditioned_inside_its_limits(kinova_ee):
    q = home_posture(kinova_ee)
    middle = middle_posture(kinova_ee)  # the stretched, singular posture
    assert weakest_singular_value(kinova_ee, middle)[0] < 1e-10
    assert weakest_singular_value(kinova_ee, q)[0] > 0.2  # [m]
    bounded = np.isfinite(kinova_ee.q_lower) & np.isfinite(kinova_ee.q_upper)
    lo, hi = kinova_ee.q_lower[bounded], kinova_ee.q_upper[bounded]
    margin = 0.1 * (hi - lo)  # a tenth of the range from either limit
    assert np.all((q[bounded] >= lo + margin - 1e-12) & (q[bounded] <= hi - margin + 1e-12))
    assert np.array_equal(q, home_posture(kinova_ee))  # deterministic
