import numpy as np
from scipy.spatial.transform import Rotation

from identification import body_check, check_consistency, fit_stribeck, pseudo_inertia
from phantom_ctrl.model.friction import StribeckFriction


def test_nominal_phantom_is_realisable_and_strict_but_for_the_flat_turret(phantom):
    report = check_consistency(phantom, n_configs=50)
    assert report.mass_matrix_positive_definite and report.realisable
    strict = {b.joint: b.consistent for b in report.bodies}
    # the URDF's turret (yaw) is a lamina: I_xx + I_yy = I_zz, J only semidefinite
    assert [j for j, ok in strict.items() if not ok] == ["yaw"]
    assert not report.physically_consistent


def _box(mass, dims, offset, rotation):
    """Standard parameters of a solid box (about the frame origin), Pinocchio's order."""
    a, b, c = dims
    I_c = mass / 12 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    R = Rotation.from_rotvec(rotation).as_matrix()
    I_o = R @ I_c @ R.T + mass * (offset @ offset * np.eye(3) - np.outer(offset, offset))
    return np.array([mass, *(mass * offset), I_o[0, 0], I_o[0, 1], I_o[1, 1], I_o[0, 2],
                     I_o[1, 2], I_o[2, 2]])  # fmt: skip


def test_pseudo_inertia_is_the_second_moment_of_the_mass():
    rng = np.random.default_rng(0)
    for _ in range(20):
        dims, offset = rng.uniform(0.01, 0.3, 3), rng.uniform(-0.2, 0.2, 3)
        pi = _box(rng.uniform(0.1, 2.0), dims, offset, rng.normal(size=3))
        J = pseudo_inertia(pi)
        check = body_check("box", pi)
        assert check.consistent and np.linalg.eigvalsh(J).min() > 0
        # Σ about the COM has the box's principal second moments m·d²/12
        S_c = J[:3, :3] - np.outer(J[:3, 3], J[:3, 3]) / J[3, 3]
        np.testing.assert_allclose(np.linalg.eigvalsh(S_c), np.sort(pi[0] * dims**2 / 12))


def test_flat_negative_and_massless_bodies_fail_the_strict_check():
    flat = _box(1.0, [0.2, 0.1, 0.0], np.zeros(3), np.zeros(3))
    assert body_check("flat", flat).realisable and not body_check("flat", flat).consistent
    bad = _box(1.0, [0.2, 0.1, 0.05], np.zeros(3), np.zeros(3))
    bad[4] = bad[6] + bad[9] + 1e-3  # I_xx > I_yy + I_zz
    assert not body_check("bad", bad).consistent and body_check("bad", bad).triangle_margin < 0
    massless = _box(1.0, [0.2, 0.1, 0.05], np.zeros(3), np.zeros(3))
    massless[0] = 0.0
    assert not body_check("massless", massless).consistent


def test_negative_inertia_is_flagged(phantom):
    import pinocchio as pin

    from phantom_ctrl.model.identified import with_parameters

    bad = with_parameters(phantom, ["elbow.ixx"], [-1e-3], "bad")
    report = check_consistency(bad, n_configs=20)
    assert not report.physically_consistent
    assert isinstance(bad.pin_model.inertias[1], pin.Inertia)


def test_stribeck_fit_recovers_a_known_law():
    true = StribeckFriction(Fc=[0.005], Fs=[0.008], Fv=[0.05], vs=[0.02])
    v = np.linspace(-1.0, 1.0, 4001)[:, None]
    fit = fit_stribeck(v, true.torque(v), vs0=0.05)
    for name in ("Fc", "Fs", "Fv", "vs"):
        np.testing.assert_allclose(getattr(fit.friction, name), getattr(true, name), rtol=1e-3)
    assert fit.rms[0] < 1e-8
