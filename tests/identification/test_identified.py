import numpy as np
import pytest
import yaml

from identification import identified_document, identify, simulate_data, write_identified
from identification.base import random_states
from phantom_ctrl.errors import ModelError
from phantom_ctrl.model.identified import load_identified, read_identified
from phantom_ctrl.sim import simulate


@pytest.fixture(scope="module")
def model_file(tmp_path_factory, phantom, phantom_reg, phantom_base, phantom_friction, helpers):
    t, q, v, a = helpers.sample(helpers.trajectory(seed=2), 10.0, rate=200.0)
    est = identify(
        phantom_reg, phantom_base, simulate_data(phantom, q, v, a, t, phantom_friction.torque)
    )
    path = tmp_path_factory.mktemp("ident") / "phantom.yaml"
    return write_identified(path, identified_document(phantom_reg, phantom_base, est))


def test_identified_model_reproduces_the_true_dynamics(model_file, phantom, phantom_reg):
    ident = load_identified(model_file, phantom)
    q, v, _ = random_states(phantom_reg, 30, seed=8)
    true, got = phantom.terms(q, v), ident.terms(q, v)
    for name in ("M", "Cv", "g"):
        ref = getattr(true, name)
        np.testing.assert_allclose(getattr(got, name), ref, atol=1e-6 * np.abs(ref).max())


def test_file_documents_the_base_parameters(model_file, phantom_base):
    ident = read_identified(model_file)
    np.testing.assert_allclose(ident.K_b, phantom_base.K_b)
    np.testing.assert_allclose(ident.K_b @ ident.standard_estimate(), ident.beta, atol=1e-14)
    assert ident.friction["viscous"] == pytest.approx([0.06, 0.048, 0.032], rel=1e-6)
    assert len(ident.base_names) == ident.beta.size


def test_missing_malformed_and_mismatched_files_raise(tmp_path, model_file, phantom, ur5):
    with pytest.raises(ModelError, match="not found"):
        load_identified(tmp_path / "nope.yaml", phantom)
    bad = tmp_path / "bad.yaml"
    bad.write_text("format: [unclosed")
    with pytest.raises(ModelError, match="YAML"):
        load_identified(bad, phantom)
    doc = yaml.safe_load(model_file.read_text())
    doc["base"]["beta"] = doc["base"]["beta"][:-1]
    short = tmp_path / "short.yaml"
    short.write_text(yaml.safe_dump(doc))
    with pytest.raises(ModelError, match="inconsistent sizes"):
        load_identified(short, phantom)
    with pytest.raises(ModelError, match="tree joints"):
        load_identified(model_file, ur5)


def test_sim_config_runs_on_the_identified_model(model_file):
    # a constant M̂ (the compiled loop of tests/sim/test_compiled.py's perturbed_estimate
    # case), then M̂(q) of the identified model (on NumPy: that loop's parts are compiled in
    # other tests)
    cfg = {
        "sim": {"duration": 0.2},
        "estimate": {"identified": str(model_file), "mass_matrix": 0.001},
    }
    log = simulate(cfg)
    assert np.all(np.isfinite(log["q"]))
    # the identified Phantom keeps the closed form: the compiled loop runs it, as NumPy does
    assert log.metadata["engine"] == "compiled"
    ref = simulate(dict(cfg, sim={"duration": 0.2, "engine": "numpy"}))
    assert np.abs(log["tau_cmd"] - ref["tau_cmd"]).max() < 1e-9 * np.abs(ref["tau_cmd"]).max()
    cfg = {"sim": {"duration": 0.2, "engine": "numpy"},
           "estimate": {"identified": str(model_file), "mass_matrix": None}}
    assert np.all(np.isfinite(simulate(cfg)["tau_cmd"]))
