"""Scoring against a known schedule: why a contact is missed (masked by a latched alarm, weak)."""

from __future__ import annotations

import numpy as np

from phantom_ctrl.detection import ThresholdDetector, detect
from phantom_ctrl.detection.scoring import score_contacts
from phantom_ctrl.disturbances.collisions import Contact

DT, REARM = 0.001, 0.2


def _contact(t0: float, peak: float = 1.0) -> Contact:
    return Contact(t0, 0.1, 0, (1.0, 0.0, 0.0), peak, "half_sine")


def _residual(t: np.ndarray, excess: list[tuple[float, float]]) -> np.ndarray:
    r = np.zeros((t.size, 2))
    for t0, T in excess:
        r[(t >= t0) & (t < t0 + T), 1] = 2.0
    return r


def test_contact_within_rearm_of_an_earlier_alarm_is_masked():
    """The cause of big contacts missed: a preceding alarm latches the detector."""
    t = np.arange(3000) * DT
    det = ThresholdDetector(np.ones(2), DT, hold=0.002, rearm=REARM)
    early, late = 0.6, 2.0  # the first starts 0.08 s after a short excess, the second 1.5 s after
    r = _residual(t, [(0.5, 0.02), (early, 0.1), (late, 0.1)])
    contacts = [_contact(early), _contact(late)]
    alarms = detect(det, t, r)
    s = score_contacts(contacts, alarms, t, r, det.threshold, armed=det.armed(r), tau_true=r)
    assert [round(a.t, 3) for a in alarms] == [0.502, round(late + 0.002, 3)]
    assert list(s.detected) == [False, True]
    assert list(s.masked) == [True, False] and not s.weak.any()
    # the same contact with no excess before it is detected
    r2 = _residual(t, [(early, 0.1), (late, 0.1)])
    assert detect(det, t, r2)[0].t > early


def test_armed_is_the_online_state():
    rng = np.random.default_rng(3)
    t = np.arange(4000) * DT
    r = rng.normal(size=(4000, 3)) * np.where(rng.random((4000, 1)) < 0.01, 3.0, 0.3)
    det = ThresholdDetector(np.full(3, 1.0), DT, hold=0.0, rearm=0.05)
    armed = det.armed(r)
    det.reset()
    for k in range(t.size):
        if det.step(t[k], r[k]) is not None:
            assert armed[k] and (k + 1 == t.size or not armed[k + 1])
    alarms = detect(det, t, r)
    assert len(alarms) > 1 and armed[0] and not armed.all()


def test_contact_whose_true_torque_stays_below_threshold_is_weak():
    t = np.arange(1000) * DT
    det = ThresholdDetector(np.ones(2), DT)
    tau_true = np.zeros((t.size, 2))
    tau_true[(t >= 0.3) & (t <= 0.4), 0] = 0.5  # a force nearly along the Jacobian's null space
    s = score_contacts([_contact(0.3)], detect(det, t, tau_true), t, tau_true, det.threshold,
                       armed=det.armed(tau_true), tau_true=tau_true)
    assert not s.detected[0] and s.weak[0] and not s.masked[0]


def test_contact_is_isolable_only_if_it_torques_its_own_link_joint():
    """Isolation by the last significant joint is defined only when the contact link's joint
    carries a significant true torque (a force through that joint's axis gives it none)."""
    t = np.arange(1000) * DT
    det = ThresholdDetector(np.ones(2), DT)
    tau_true = np.zeros((t.size, 2))
    during = (t >= 0.3) & (t <= 0.4)
    tau_true[during, 0] = 3.0  # contact on link 2: joint 1 torqued, joint 2 (its own) barely
    tau_true[during, 1] = 0.2
    s = score_contacts([_contact(0.3)], detect(det, t, tau_true), t, tau_true, det.threshold,
                       tau_true=tau_true, links=[2])
    assert s.detected[0] and not s.isolable[0] and s.isolated[0] == 1
    tau_true[during, 1] = 1.5
    s = score_contacts([_contact(0.3)], detect(det, t, tau_true), t, tau_true, det.threshold,
                       tau_true=tau_true, links=[2])
    assert s.isolable[0] and s.isolated[0] == 2


def test_isolation_significance_below_the_detection_threshold():
    """A contact-link joint over its contact-free level but under the (multiplied) detection
    threshold counts for isolation, and the isolability follows the same level."""
    t = np.arange(1000) * DT
    det = ThresholdDetector(np.full(2, 2.0), DT)
    tau = np.zeros((t.size, 2))
    during = (t >= 0.3) & (t <= 0.4)
    tau[during] = [5.0, 1.5]  # contact on link 2; joint 2 between 1 (free max) and 2 (threshold)
    alarms = detect(det, t, tau)
    s = score_contacts([_contact(0.3)], alarms, t, tau, det.threshold, tau_true=tau, links=[2])
    assert s.detected[0] and s.isolated[0] == 1 and not s.isolable[0]
    s = score_contacts([_contact(0.3)], alarms, t, tau, det.threshold, tau_true=tau, links=[2],
                       significance=np.ones(2))
    assert s.isolated[0] == 2 and s.isolable[0]
