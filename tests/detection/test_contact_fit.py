"""Contact-point isolation: a point force fitted on candidate surface points of the links."""

from __future__ import annotations

import numpy as np
import pytest

from phantom_ctrl.detection.isolation import ContactFit, fit_contact, isolate
from phantom_ctrl.disturbances.collisions import ContactSite, site_jacobian, site_link
from phantom_ctrl.errors import ConfigError, ModelError, ShapeError
from phantom_ctrl.model.surface import link_meshes, sample_surface, surface_jacobians

HOME = np.array([0.0, -0.7, 0.0, -2.2, 0.0, 1.5, 0.7])


@pytest.fixture(scope="module")
def panda():
    from phantom_ctrl.model.loading import load_robot

    return load_robot("panda", ee_frame="panda_hand_tcp")


@pytest.fixture(scope="module")
def fit(panda):
    return ContactFit(panda, per_link=300, seed=1)


def _push(n: np.ndarray, rng: np.random.Generator, cone_deg: float = 45.0) -> np.ndarray:
    from phantom_ctrl.disturbances.collisions import push_direction

    return push_direction(n, cone_deg, rng)


def test_surface_points_lie_on_the_meshes_and_the_draw_is_seeded(panda):
    a = sample_surface(panda, 50, seed=3, links=[4, 7])
    b = sample_surface(panda, 50, seed=3, links=[4, 7])
    c = sample_surface(panda, 50, seed=4, links=[4, 7])
    np.testing.assert_array_equal(a.offsets, b.offsets)
    assert a.frames == b.frames
    assert not np.allclose(a.offsets, c.offsets)
    assert (np.bincount(a.links) == [0, 0, 0, 0, 50, 0, 0, 50]).all()
    np.testing.assert_allclose(np.linalg.norm(a.normals, axis=1), 1.0, atol=1e-12)
    meshes = link_meshes(panda)
    for i in range(0, len(a), 7):  # each point is in the plane of a triangle of its frame
        tri = np.concatenate([m.vertices[m.faces] for m in meshes if m.frame == a.frames[i]])
        n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        n /= np.linalg.norm(n, axis=1, keepdims=True).clip(1e-300)
        assert np.abs(np.einsum("ij,ij->i", a.offsets[i] - tri[:, 0], n)).min() < 1e-9


def test_surface_jacobians_match_the_site_jacobian_and_the_link(panda):
    pts = sample_surface(panda, 4, seed=5)
    q = HOME + 0.3
    J, _ = surface_jacobians(panda, q, pts)
    for i in range(len(pts)):
        site = ContactSite(pts.frames[i], tuple(pts.offsets[i]))
        np.testing.assert_allclose(J[i], site_jacobian(panda, q, site)[0], atol=1e-12)
        assert site_link(panda, site) == pts.links[i]


def test_min_axis_distance_is_the_own_joint_lever(panda):
    pts = sample_surface(panda, 30, seed=6, links=[5, 6], min_axis_distance=0.05)
    J, _ = surface_jacobians(panda, HOME, pts)
    lever = np.linalg.norm(J[np.arange(len(pts)), :, pts.links - 1], axis=1)
    assert lever.min() >= 0.05 - 1e-12


def _pushes(panda, pts, seed):
    """Per point: a random configuration near home and the torque of a 20 N push there."""
    rng = np.random.default_rng(seed)
    for i in range(len(pts)):
        q = HOME + rng.uniform(-0.4, 0.4, 7)
        J, N = surface_jacobians(panda, q, pts.select([i]))
        yield i, q, J[0], N[0], J[0].T @ (20.0 * _push(N[0], rng))


def test_noise_free_push_is_fitted_exactly_and_any_other_link_named_fits_exactly_too(panda):
    """With the true point among the candidates its link's cost is 0; a different link is
    only named when one of its points explains the torques exactly as well (ambiguity of
    the data, not of the method)."""
    pts = sample_surface(panda, 60, seed=1)
    truth = sample_surface(panda, 4, seed=99, links=[4, 5, 6, 7], min_axis_distance=0.04)
    c = np.full(7, 0.05)  # the contact-free level [N·m]
    for i, q, _, _, tau in _pushes(panda, truth, 7):
        cands = ContactFit(panda, points=_join(pts, truth.select([i])))
        cost, F = cands.costs(q, tau, c)
        assert cost[-1] < 1e-12  # the true point fits exactly, pushing in
        best = int(np.argmin(cost))
        assert cost[best] < 1e-12
        assert cands.isolate(q, tau, c) == cands.points.links[best]


def _join(a, b):
    from phantom_ctrl.model.surface import SurfacePoints

    return SurfacePoints(a.frames + b.frames, np.concatenate([a.offsets, b.offsets]),
                         np.concatenate([a.normals, b.normals]), np.concatenate([a.links,
                                                                                  b.links]))


def test_noise_free_pushes_at_other_points_than_the_candidates_mostly_isolate(panda, fit):
    """Surface pushes drawn with another seed than the candidates on links 4-7: right in at
    least 90 % of the cases (the rest are exact ambiguities between adjacent links and the
    candidates' spacing)."""
    truth = sample_surface(panda, 40, seed=99, links=[4, 5, 6, 7], min_axis_distance=0.04)
    ok = [fit.isolate(q, tau, np.full(7, 0.05)) == truth.links[i]
          for i, q, _, _, tau in _pushes(panda, truth, 7)]
    assert np.mean(ok) >= 0.9


def test_force_nearly_through_the_own_joint_axis_fails_the_joint_rule_not_the_fit(panda, fit):
    """A push whose own-joint torque is half the significance level (its line of action
    nearly crosses that joint's axis): the last-significant-joint rule names an earlier link
    every time; the point fit, reading the torques on the joints before it, the right one."""
    rng = np.random.default_rng(8)
    pts = sample_surface(panda, 40, seed=98, links=[4, 5, 6, 7], min_axis_distance=0.04)
    c = np.full(7, 0.5)  # significance level [N·m]
    joint_rule, fitted = [], []
    for i in range(len(pts)):
        k = int(pts.links[i])
        q = HOME + rng.uniform(-0.3, 0.3, 7)
        J, N = surface_jacobians(panda, q, pts.select([i]))
        lever = np.linalg.norm(J[0][:, k - 1])
        jk = J[0][:, k - 1] / lever
        F = -N[0] - (-N[0] @ jk) * jk  # the inward normal with its joint-k torque removed
        if np.linalg.norm(F) < 0.8:  # the normal is mostly along the lever: skip
            continue
        F = 20.0 * F / np.linalg.norm(F) - 0.5 * c[k - 1] / lever * jk
        tau = J[0].T @ F
        assert abs(abs(tau[k - 1]) - 0.5 * c[k - 1]) < 1e-9 and np.all(np.abs(tau[k:]) < 1e-9)
        joint_rule.append(isolate(tau[None], c) == k)
        fitted.append(fit.isolate(q, tau, c) == k)
    assert len(fitted) >= 80
    assert not any(joint_rule)  # the joint rule: an earlier link, always
    assert np.mean(fitted) >= 0.9  # the fit: the contact's link


def test_unilateral_fit_rejects_a_pull(panda):
    """F·n ≤ 0: a pull at the point (outward) costs more than the same push."""
    pts = sample_surface(panda, 1, seed=2, links=[5])
    J, N = surface_jacobians(panda, HOME, pts)
    c = np.full(7, 0.1)
    push = J[0].T @ (-10.0 * N[0])
    cost_push, F_push = fit_contact(push, c, J, N)
    cost_pull, F_pull = fit_contact(-push, c, J, N)
    assert cost_push[0] < 1e-12 and F_push[0] @ N[0] < 0
    assert cost_pull[0] > 1.0 and F_pull[0] @ N[0] <= 1e-12
    free, _ = fit_contact(-push, c, J, None)
    assert free[0] < 1e-12


def test_fit_rejects_bad_shapes_and_thresholds():
    J = np.zeros((4, 3, 7))
    with pytest.raises(ShapeError):
        fit_contact(np.zeros(6), np.ones(7), J)
    with pytest.raises(ShapeError):
        fit_contact(np.zeros((2, 7)), np.ones(7), J)
    with pytest.raises(ShapeError):
        fit_contact(np.zeros(7), np.ones(7), np.zeros((4, 7, 3)))
    with pytest.raises(ShapeError):
        fit_contact(np.zeros(7), np.ones(7), J, np.zeros((3, 3)))
    with pytest.raises(ConfigError, match="positive"):
        fit_contact(np.zeros(7), np.zeros(7), J)


def test_contact_fit_rejects_mismatched_samples(fit):
    with pytest.raises(ShapeError):
        fit.isolate(np.zeros((2, 7)), np.zeros((3, 7)), np.ones(7))


def test_robot_without_collision_geometry_is_a_clear_error(panda):
    from phantom_ctrl.model.loading import load_phantom

    with pytest.raises(ModelError, match="collision geometry"):
        ContactFit(load_phantom(), per_link=10)
    with pytest.raises(ModelError, match="link"):
        sample_surface(panda, 5, seed=0, links=[9])
    with pytest.raises(ConfigError):
        sample_surface(panda, 0, seed=0)


def test_experiment_contact_fit_on_the_phantom_is_a_config_error():
    from phantom_ctrl.experiments.studies import collision_detection as cd
    from phantom_ctrl.model.loading import load_phantom

    params = cd.Params(sites=[{"frame": "ee"}], isolation="contact_fit")
    with pytest.raises(ConfigError, match="collision geometry"):
        cd._contact_fit(params, load_phantom())
    assert cd._contact_fit(params.model_copy(update={"isolation": "auto"}), load_phantom()) is None


def test_experiment_needs_exactly_one_site_source():
    from pydantic import ValidationError

    from phantom_ctrl.experiments.studies import collision_detection as cd

    with pytest.raises(ValidationError, match="sites"):
        cd.Params()
    with pytest.raises(ValidationError, match="sites"):
        cd.Params(sites=[{"frame": "ee"}], surface_sites={"links": [4]})
