"""Every detector through one conformance test; isolation from the torque pattern."""

from __future__ import annotations

import numpy as np
import pytest

from phantom_ctrl.detection import Detector, ThresholdDetector, detect, isolate
from phantom_ctrl.disturbances.collisions import ContactSite, site_jacobian, site_link
from phantom_ctrl.errors import ConfigError

DT = 0.001


def _fixed() -> tuple[ThresholdDetector, None]:
    return ThresholdDetector(np.full(3, 1.0), DT, hold=0.003, rearm=0.05), None


def _scaled() -> tuple[ThresholdDetector, np.ndarray]:
    rng = np.random.default_rng(5)
    return ThresholdDetector(np.full(3, 2.0), DT, hold=0.003, rearm=0.05), rng.uniform(
        0.4, 0.6, size=(4000, 3))


DETECTORS = {"fixed": _fixed, "std_scaled": _scaled}


def _signal(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, list[float]]:
    t = np.arange(4000) * DT
    r = 0.3 * rng.standard_normal((4000, 3)).clip(-2, 2)
    starts = [0.5, 1.5, 2.5]
    for t0 in starts:
        sel = (t >= t0) & (t < t0 + 0.05)
        r[sel, 1] += 3.0
    r[(t >= 3.5) & (t < 3.5 + 0.0015), 2] += 5.0  # shorter than the hold: not a collision
    return t, r, starts


@pytest.mark.parametrize("name", DETECTORS)
def test_detector_conformance(name):
    det, scale = DETECTORS[name]()
    assert isinstance(det, Detector)
    t, r, starts = _signal(np.random.default_rng(0))
    offline = detect(det, t, r, scale)
    det.reset()
    online = [a for k in range(t.size) if (a := det.step(
        t[k], r[k], None if scale is None else scale[k])) is not None]
    assert online == offline
    assert len(offline) == len(starts)
    for a, t0 in zip(offline, starts, strict=True):
        delay = a.t - t0
        assert 0 < delay <= det.hold + 2 * DT
        assert 2 in a.joints
    # no alarm on the residual alone, whatever its sign
    assert detect(det, t, np.zeros_like(r), scale) == []
    assert len(detect(det, t, -r, scale)) == len(starts)


def test_detector_rejects_bad_thresholds():
    with pytest.raises(ConfigError, match="threshold"):
        ThresholdDetector(np.array([1.0, 0.0]), DT)


def test_isolation_is_the_contact_link_on_the_panda():
    from phantom_ctrl.model.loading import load_robot

    robot = load_robot("panda", ee_frame="panda_hand_tcp")
    q = np.array([0.1, -0.7, 0.1, -2.2, 0.1, 1.5, 0.7])
    rng = np.random.default_rng(1)
    for k in (4, 5, 6, 7):
        site = ContactSite(f"panda_link{k}", (0.05, 0.05, 0.05))
        assert site_link(robot, site) == k
        F = 10.0 * rng.normal(size=3)
        tau = site_jacobian(robot, q, site)[0].T @ F
        assert np.all(np.abs(tau[k:]) < 1e-9)  # a force on link k moves no joint past k
        assert isolate(tau[None], np.full(7, 1e-6)) == k


def _panda_sites() -> list[ContactSite]:
    """The Panda experiment's contact sites (drawn on the link surfaces by its config)."""
    from pathlib import Path

    import yaml

    from phantom_ctrl.experiments.registry import parse_experiment
    from phantom_ctrl.experiments.studies import collision_detection as cd
    from phantom_ctrl.model.loading import load_robot

    raw = yaml.safe_load((Path(__file__).parents[2] / "configs" /
                          "collision_detection_panda.yaml").read_text())
    _, _, params = parse_experiment(raw)
    sites = cd._sites(params, load_robot("panda", ee_frame="panda_hand_tcp"))
    return [ContactSite(s["frame"], tuple(s["offset"]), tuple(s["normal"])) for s in sites]


def test_panda_contact_sites_torque_their_own_joint_and_none_past_it():
    """A force at a Panda link frame's origin gives its own joint no torque (the origin is on
    that joint's axis); the experiment's sites, on the link bodies, torque it."""
    from phantom_ctrl.model.loading import load_robot

    robot = load_robot("panda", ee_frame="panda_hand_tcp")
    rng = np.random.default_rng(2)
    from phantom_ctrl.model.surface import frame_link

    for site in _panda_sites():
        k = site_link(robot, site)
        assert frame_link(robot, site.frame) == k  # the hand and fingers are on link 7
        origin = ContactSite(site.frame)
        for _ in range(5):
            q = rng.uniform(-0.5, 0.5, 7) + np.array([0.0, -0.7, 0.0, -2.2, 0.0, 1.5, 0.7])
            F = rng.normal(size=3)
            if site.frame == f"panda_link{k}":  # the hand's origin is not on joint 7's axis
                assert abs((site_jacobian(robot, q, origin)[0].T @ F)[k - 1]) < 1e-9
            J = site_jacobian(robot, q, site)[0]
            tau = J.T @ F
            assert np.all(np.abs(tau[k:]) < 1e-9)
            # the lever arm about joint k is the site's distance from the axis: > 4 cm
            assert np.linalg.norm(J[:, k - 1]) > 0.04
            assert isolate(tau[None], np.full(7, 1e-9)) == k  # noise-free isolation is exact


def test_site_jacobian_matches_finite_differences():
    import pinocchio as pin

    from phantom_ctrl.model.loading import load_robot

    robot = load_robot("panda", ee_frame="panda_hand_tcp")
    site = ContactSite("panda_link5", (0.05, -0.03, 0.08))
    q = np.array([0.1, -0.7, 0.1, -2.2, 0.1, 1.5, 0.7])
    m, d, fid = robot.pin_model, robot.pin_model.createData(), robot.pin_model.getFrameId(
        site.frame)

    def point(qc):
        pin.framesForwardKinematics(m, d, qc)
        return d.oMf[fid].act(np.asarray(site.offset))

    h = 1e-6
    J_fd = np.stack([(point(q + h * e) - point(q - h * e)) / (2 * h) for e in np.eye(7)], 1)
    R = robot.task_pose[0]
    assert np.allclose(site_jacobian(robot, q, site)[0], R.T @ J_fd, atol=1e-6)
