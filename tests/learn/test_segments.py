"""Gaps split a log and are never interpolated across; resampling onto dt is linear."""

from __future__ import annotations

import numpy as np
import pytest

from phantom_ctrl.learn import JointLog, split_log

DT = 1e-3  # s


def _log(t, q=None, v=None, tau=None):
    q = np.stack([np.sin(3 * t), t**2, 0.5 * t], axis=1) if q is None else q
    tau = np.stack([t, -t, 2 * t + 1], axis=1) if tau is None else tau
    return JointLog("log", t, q, tau, v)


def test_regular_stamps_are_kept_bit_for_bit():
    t = 0.25 + np.arange(800) * DT
    log = _log(t, v=np.ones((800, 3)))
    seg, = split_log(log, DT, 5.0, 0.5).segments
    assert not seg.resampled
    np.testing.assert_array_equal(seg.t, log.t)
    np.testing.assert_array_equal(seg.q, log.q)
    np.testing.assert_array_equal(seg.tau_cmd, log.tau_cmd)


def test_jittered_stamps_are_resampled_onto_dt():
    rng = np.random.default_rng(0)
    t = np.arange(1000) * DT + rng.uniform(-0.4, 0.4, 1000) * DT
    lin = np.stack([2 * t, -t, t + 3], axis=1)  # linear signals are reproduced exactly
    seg, = split_log(_log(t, q=lin, tau=lin, v=lin), DT, 5.0, 0.5).segments
    assert seg.resampled
    np.testing.assert_allclose(np.diff(seg.t), DT, rtol=0, atol=1e-12)
    assert seg.t[0] == t[0] and seg.t[-1] <= t[-1]
    expect = np.stack([2 * seg.t, -seg.t, seg.t + 3], axis=1)
    for a in (seg.q, seg.v, seg.tau_cmd):
        np.testing.assert_allclose(a, expect, rtol=0, atol=1e-12)


def test_gap_splits_and_is_reported():
    t = np.concatenate([np.arange(700) * DT, 0.7 + 0.05 + np.arange(900) * DT])  # 51 ms gap
    split = split_log(_log(t), DT, 5.0, 0.5)
    assert len(split.gaps) == 1
    assert split.gaps[0].t_s == pytest.approx(0.699)
    assert split.gaps[0].duration_s == pytest.approx(0.051)
    first, second = split.segments
    assert first.t[-1] == t[699] and second.t[0] == t[700]  # nothing inside the gap
    assert (first.index, second.index) == (0, 1)


def test_interval_just_below_the_gap_threshold_is_interpolated():
    t = np.concatenate([np.arange(700) * DT, 0.699 + 4.9 * DT + np.arange(700) * DT])
    split = split_log(_log(t), DT, 5.0, 0.5)
    assert not split.gaps and len(split.segments) == 1 and split.segments[0].resampled


def test_short_segments_are_dropped_and_reported():
    t = np.concatenate([np.arange(100) * DT, 1.0 + np.arange(700) * DT])
    split = split_log(_log(t), DT, 5.0, 0.5)
    assert len(split.segments) == 1 and split.segments[0].t[0] == 1.0
    assert split.short == ((0.0, pytest.approx(0.099)),)


def test_velocity_from_positions_is_second_order():
    errs = []
    for h in (2e-3, 1e-3):
        t = np.arange(int(1.0 / h) + 1) * h
        seg, = split_log(_log(t), h, 5.0, 0.5).segments
        exact = np.stack([3 * np.cos(3 * t), 2 * t, 0.5 + 0 * t], axis=1)
        errs.append(np.abs(seg.v - exact).max())
    assert errs[1] < 1e-4  # rad/s
    assert errs[0] / errs[1] == pytest.approx(4.0, rel=0.1)  # O(h²), also at the ends
