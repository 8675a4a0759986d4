"""Isolation over the alarm episode: the last joint significant at the normalised peak."""

from __future__ import annotations

import numpy as np
import pytest

from phantom_ctrl.detection.isolation import alarm_episode, isolate
from phantom_ctrl.disturbances.collisions import ContactSite, pulse, site_jacobian, site_link
from phantom_ctrl.errors import ConfigError, ShapeError

from .test_detector import _panda_sites


def test_noise_free_contact_pulses_on_each_panda_link_isolate_exactly():
    """τ(t) = J_site(q)ᵀ F·s(t) for a pulse s: the episode's peak pattern is the contact link."""
    from phantom_ctrl.model.loading import load_robot

    robot = load_robot("panda", ee_frame="panda_hand_tcp")
    rng = np.random.default_rng(3)
    s = pulse(np.linspace(0.0, 1.0, 60), "half_sine")
    home = np.array([0.0, -0.7, 0.0, -2.2, 0.0, 1.5, 0.7])
    for site in _panda_sites():
        k = site_link(robot, site)
        for _ in range(5):
            J = site_jacobian(robot, home + rng.uniform(-0.5, 0.5, 7), site)[0]
            F = rng.normal(size=3)
            F *= 5.0 / np.linalg.norm(F)
            tau = s[:, None] * (J.T @ F)[None]
            c = 0.01 * np.abs(tau).max(axis=0).clip(1e-9)  # every torqued joint significant
            c[k:] = 1e-6  # joints past the link carry none
            ep = alarm_episode(tau, c, int(np.argmax((np.abs(tau) > c).any(axis=1))), 200)
            assert isolate(tau[ep], c) == k
            assert isolate(tau[ep], c, rule="any") == k


def test_distal_residual_just_below_threshold_does_not_move_the_isolation():
    c = np.array([1.0, 1.0, 1.0, 0.2])
    r = np.zeros((50, 4))
    r[10:30, :3] = [3.0, 2.0, 1.5]  # a contact on link 3
    r[10:30, 3] = 0.2 * (1 - 1e-6)  # joint 4 just under its threshold throughout
    assert isolate(r, c) == 3 and isolate(r, c, rule="any") == 3
    r[10:30, 3] = 0.2 * (1 + 1e-6)  # just over: the last significant joint is 4
    assert isolate(r, c) == 4


def test_cross_talk_away_from_the_peak_moves_only_the_any_rule():
    """A distal transient over threshold at another instant than the contact's peak."""
    c = np.ones(3)
    r = np.zeros((40, 3))
    r[5:25, :2] = [4.0, 3.0]  # contact on link 2, peak normalised residual 4
    r[30, 2] = 1.5  # joint 3 crosses its threshold once, later
    assert isolate(r, c) == 2
    assert isolate(r, c, rule="any") == 3


def test_isolation_is_scale_invariant_per_joint():
    """Normalised by the thresholds: scaling a joint's residual and threshold together keeps it."""
    rng = np.random.default_rng(4)
    r, c = rng.normal(size=(30, 5)), np.full(5, 0.8)
    g = rng.uniform(0.1, 10.0, 5)
    assert isolate(r * g, c * g) == isolate(r, c)


def test_alarm_episode_ends_when_every_joint_is_back_below():
    c = np.ones(2)
    r = np.zeros((100, 2))
    r[10:20, 0], r[15:35, 1] = 2.0, 2.0
    ep = alarm_episode(r, c, 10, 1000)
    assert (ep.start, ep.stop) == (10, 35)
    assert alarm_episode(r, c, 10, 5) == slice(10, 15)  # capped
    assert alarm_episode(r, c, 50, 10) == slice(50, 51)  # the alarm sample at least


def test_isolation_rejects_bad_input():
    with pytest.raises(ShapeError):
        isolate(np.zeros((5, 3)), np.ones(2))
    with pytest.raises(ConfigError, match="positive"):
        isolate(np.zeros((5, 2)), np.array([1.0, 0.0]))
    with pytest.raises(ConfigError, match="rule"):
        isolate(np.zeros((5, 2)), np.ones(2), rule="first")  # type: ignore[arg-type]
    with pytest.raises(ShapeError):
        alarm_episode(np.zeros((5, 2)), np.ones(2), 7, 3)


def test_site_origin_on_the_axis_is_not_isolable_noise_free():
    """A force at the link frame's origin (on its joint axis) isolates an earlier link."""
    from phantom_ctrl.model.loading import load_robot

    robot = load_robot("panda", ee_frame="panda_hand_tcp")
    q = np.array([0.1, -0.7, 0.1, -2.2, 0.1, 1.5, 0.7])
    tau = site_jacobian(robot, q, ContactSite("panda_link5"))[0].T @ np.array([1.0, 2.0, 3.0])
    assert isolate(tau[None], np.full(7, 1e-6)) < 5
