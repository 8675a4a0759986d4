import numpy as np

from identification import check_consistency, fit_stribeck
from phantom_ctrl.model.friction import StribeckFriction


def test_nominal_phantom_is_consistent(phantom):
    report = check_consistency(phantom, n_configs=50)
    assert report.mass_matrix_positive_definite and report.physically_consistent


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
