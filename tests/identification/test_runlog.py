import numpy as np

from identification import (
    Conditioning,
    FrictionTerms,
    Regressor,
    base_parameters,
    condition,
    from_log,
    identify,
)
from phantom_ctrl.sim import simulate

CFG = {
    "robot": {"name": "phantom"},
    "sim": {"duration": 6.0, "log_every": 1},
    "estimate": {"model_error": 0.0, "mass_matrix": None},
    # the default NDOB, not compensated (tests/controllers/test_impedance.py's compiled loop)
    "compensation": {"source": "none"},
    "friction": {"enabled": True},  # Table I Stribeck friction, discontinuous sign
    "trajectory": {
        "type": "exciting",
        "base_frequency": 0.2,
        "v_max": 2.0,
        "a_max": 10.0,
        "seed": 3,
    },
}


def test_identifies_from_a_closed_loop_runlog(tmp_path, phantom):
    log = simulate(CFG)
    path = log.to_parquet(tmp_path / "run.parquet")
    reg = Regressor(phantom, FrictionTerms(), inertial="nonzero")
    base = base_parameters(reg)
    # forward differences invert the simulator's semi-implicit Euler step exactly; samples
    # slower than 0.02 rad/s are dropped (sign(θ̇) and the Stribeck region, vs ≈ 3e-4 rad/s)
    data = condition(from_log(path), cutoff=None, scheme="forward")
    est = identify(reg, base, data, conditioning=Conditioning(trim=0.01, velocity_threshold=0.02))
    pi = np.array(reg.reference)
    fv, fc = [0.06, 0.048, 0.032], [0.0049, 0.0031, 0.001]
    for k, name in enumerate(reg.names):
        kind, _, c = name.rpartition(".")
        if kind in ("viscous", "coulomb"):
            i = phantom.actuated_names.index(c)
            pi[k] = fv[i] if kind == "viscous" else fc[i]
    true = base.from_standard(pi)
    assert np.all(np.abs(est.beta - true) <= 1e-3 * np.abs(true))
