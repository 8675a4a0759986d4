"""Physically consistent identification (SDP on the pseudo-inertia LMIs)."""

from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.stats import chi2

from identification import (
    Conditioning,
    JointData,
    check_consistency,
    check_parameters,
    consistent_least_squares,
    format_table,
    identify_consistent,
    least_squares,
    load_identification_config,
    prepare,
    pseudo_inertia,
    row_weights,
    run_identification,
)
from identification.pipeline import write_result
from phantom_ctrl.errors import ConfigError, ShapeError
from phantom_ctrl.model.identified import (
    load_identified,
    read_identified,
    standard_parameters,
    with_parameters,
)

CONFIGS = Path(__file__).resolve().parents[2] / "configs"


@pytest.fixture(scope="module")
def truth(phantom, phantom_reg, phantom_friction):
    """A PHANToM whose bodies differ from the URDF (the prior) by ±20 %, and its π."""
    rng = np.random.default_rng(5)
    robot = phantom.with_scaled_inertias(rng.uniform(0.8, 1.2, len(phantom.body_names)))
    pi = standard_parameters(robot, phantom_reg.names)
    for k, name in enumerate(phantom_reg.names):
        kind, _, coord = name.rpartition(".")
        if kind in ("viscous", "coulomb"):
            law = phantom_friction.Fv if kind == "viscous" else phantom_friction.Fc
            pi[k] = law[phantom.actuated_names.index(coord)]
    return robot, pi


def _data(truth, friction, helpers, duration, rate, sigma):
    """Exact states, white torque noise σ [N·m]: every weighted row has unit variance."""
    robot, _ = truth
    t, q, v, a = helpers.sample(helpers.trajectory(seed=1, duration=duration), duration, rate)
    tau = robot.inverse_dynamics(q, v, a) + friction.torque(v)
    tau = tau + sigma * np.random.default_rng(3).standard_normal(tau.shape)
    return JointData(t, q, tau, v, a)


@pytest.fixture(scope="module", params=["informative", "poor"])
def case(request, truth, phantom_reg, phantom_base, phantom_friction, helpers):
    """(data, W_b, τ, weights, SDP estimate) on 20 s at 100 Hz, σ = 1 mN·m, or 5 s at 20 Hz, 10×."""
    duration, rate, sigma = (20.0, 100.0, 1e-3) if request.param == "informative" else (5, 20, 1e-2)
    data = _data(truth, phantom_friction, helpers, duration, rate, sigma)
    W_b, tau = prepare(phantom_reg, phantom_base, data)
    w = row_weights(W_b, tau, "ols")
    est = consistent_least_squares(phantom_reg, phantom_base, W_b, tau, w)
    return data, W_b, tau, w, est


def test_sdp_solution_passes_the_independent_numpy_check(case, phantom, phantom_reg):
    *_, est = case
    assert est.status == "optimal" and est.physically_consistent
    model = with_parameters(phantom, phantom_reg.names, est.parameters, "sdp")
    assert check_consistency(model, n_configs=20).physically_consistent
    pi = np.asarray(est.parameters)
    assert set(est.constrained) == {"yaw", "drive3", "parallel", "shoulder", "elbow"}
    for joint in est.constrained:  # the tree bodies, not the three actuated links
        assert pi[phantom_reg.names.index(f"{joint}.m")] > 0
        body = model.pin_model.inertias[model.pin_model.getJointId(joint)]
        assert np.linalg.eigvalsh(pseudo_inertia(body.toDynamicParameters())).min() > 0
    friction = [k for k, n in enumerate(phantom_reg.names) if n.startswith(("viscous", "coulomb"))]
    assert np.all(pi[friction] >= 0)


def test_sdp_reproduces_the_torques_as_well_as_least_squares(case, phantom_reg, phantom_base):
    """The truth is feasible, so the excess residual stays below the truth's own χ²_b quantile."""
    data, W_b, tau, w, est = case
    W = phantom_reg.matrix(data.q, data.v, data.a)  # standard regressor: W π, no base map
    rss_sdp = np.sum(((tau - W @ est.parameters) * w) ** 2)
    rss_ls = np.sum(((tau - W_b @ least_squares(W_b, tau, "ols").beta) * w) ** 2)
    assert rss_ls <= rss_sdp * (1 + 1e-12)
    assert rss_sdp - rss_ls <= chi2.ppf(0.999, phantom_base.count)
    np.testing.assert_allclose(rss_sdp - rss_ls, est.excess_chi2, rtol=1e-6, atol=1e-6)


def test_inconsistent_least_squares_is_made_consistent_and_nearer_the_truth(
    case, truth, phantom, phantom_reg, phantom_base
):
    data, W_b, tau, w, est = case
    beta = least_squares(W_b, tau, "ols").beta
    ref = np.asarray(phantom_reg.reference)
    pi_min = ref + np.linalg.pinv(phantom_base.K_b) @ (beta - phantom_base.K_b @ ref)
    assert not all(b.consistent for b in check_parameters(phantom, phantom_reg.names, pi_min))
    # with no prior the SDP projects β̂ onto a convex set holding the truth (in the metric of
    # the weighted rows), so it cannot move away from the truth
    proj = consistent_least_squares(phantom_reg, phantom_base, W_b, tau, w, prior_weight=0.0)
    assert proj.physically_consistent
    A = (W_b * w[None, :, None]).reshape(-1, phantom_base.count)
    beta_true = phantom_base.from_standard(truth[1])
    d_sdp, d_ls = (np.linalg.norm(A @ (b - beta_true)) for b in (proj.beta, beta))
    assert d_sdp <= d_ls * (1 + 1e-6)


def test_scs_solves_the_same_problem(case, phantom_reg, phantom_base):
    data, *_, est = case
    scs = identify_consistent(phantom_reg, phantom_base, data, "ols", solver="SCS")
    assert scs.physically_consistent
    assert scs.excess_chi2 <= est.excess_chi2 + 1e-3 * (1 + est.excess_chi2)


@pytest.mark.parametrize(
    "kwargs, error",
    [
        ({"margin": 0.0}, ConfigError),
        ({"margin": 0.6}, ConfigError),
        ({"prior_weight": -1.0}, ConfigError),
        ({"solver": "MOSEK"}, ConfigError),
        ({"weights": np.ones(2)}, ShapeError),
    ],
)
def test_bad_settings_raise(case, phantom_reg, phantom_base, kwargs, error):
    _, W_b, tau, *_ = case
    with pytest.raises(error):
        consistent_least_squares(phantom_reg, phantom_base, W_b, tau, **kwargs)


@pytest.fixture(scope="module")
def shipped(tmp_path_factory):
    cfg = load_identification_config(CONFIGS / "identification_phantom.yaml")
    result = run_identification(cfg)
    path = write_result(result, tmp_path_factory.mktemp("shipped"), cfg.output)
    return result, path


def test_shipped_identification_is_consistent_and_within_two_percent(shipped):
    result, _ = shipped
    assert result.consistency.physically_consistent and result.consistent is not None
    assert not result.minimal_norm_consistent  # what the SDP fixes
    true = result.true_beta
    assert np.all(np.abs(result.estimate.beta - true) <= 0.02 * np.abs(true))
    assert np.all(np.abs(result.consistent.beta - true) <= 0.02 * np.abs(true))
    assert format_table(result).endswith("standard parameters physically consistent: True")


def test_file_carries_the_consistent_parameters_and_old_files_still_load(
    shipped, phantom, tmp_path
):
    result, path = shipped
    ident = read_identified(path)
    np.testing.assert_array_equal(ident.standard, result.consistent.parameters)
    model = load_identified(path, phantom)
    assert check_consistency(model, n_configs=20).physically_consistent
    old = yaml.safe_load(path.read_text())
    del old["standard"]  # a file written before the section existed
    (tmp_path / "old.yaml").write_text(yaml.safe_dump(old))
    legacy = read_identified(tmp_path / "old.yaml")
    assert legacy.standard is None
    legacy_model = load_identified(tmp_path / "old.yaml", phantom)
    q = np.array([[0.1, 0.7, 0.9]])
    M_old, M_new = legacy_model.mass_matrix(q), model.mass_matrix(q)
    np.testing.assert_allclose(M_old, M_new, rtol=0.02)  # same data, the same dynamics


def test_data_conditioning_is_shared_with_identify(case, phantom_reg, phantom_base):
    data, *_ = case
    c = Conditioning(trim=0.5, decimate=2)
    W_b, tau = prepare(phantom_reg, phantom_base, data, c)
    est = identify_consistent(phantom_reg, phantom_base, data, "ols", c)
    np.testing.assert_allclose(est.beta_ls, least_squares(W_b, tau, "ols").beta, rtol=1e-9)
