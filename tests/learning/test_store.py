from types import SimpleNamespace

import numpy as np
import pytest
import yaml
from sklearn.neural_network import MLPRegressor

from phantom_ctrl.controllers.compensation import NoCompensation
from phantom_ctrl.errors import ModelError, NotFittedError
from phantom_ctrl.learning import BayesianMLPRegressor, CascadeForwardRegressor, NARXRegressor
from phantom_ctrl.learning.domain import acceleration_bound_of, fit_acceleration_range, std_model
from phantom_ctrl.learning.features import FeatureRegressor
from phantom_ctrl.learning.store import FORMAT, VERSION, load_network, save_network

TINY = dict(hidden_layer_sizes=3, max_epochs=4, validation_fraction=0.25, random_state=0)


def task_data(n=40, seed=0):
    """X = [x, ẋ] (n, 6) and a smooth τ_int-like target (n, 3)."""
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1.0, 1.0, size=(n, 6))
    y = np.c_[np.sin(X[:, 0]), X[:, 1] * X[:, 3], np.tanh(X[:, 4] / 0.3)]
    return X, y


@pytest.fixture(scope="module")
def data():
    return task_data()


@pytest.fixture(scope="module")
def models(data):
    X, y = data
    qdd = np.random.default_rng(1).standard_normal((X.shape[0], 3))
    fnn = BayesianMLPRegressor(**TINY).fit(X, y[:, 0])  # 1-d target: single_output
    cnn = CascadeForwardRegressor(**TINY).fit(X, y)
    wrapped = FeatureRegressor(BayesianMLPRegressor(**TINY),
                               features=["x", "xdot", "tanh_xdot"], velocity_scale=0.3).fit(X, y)
    lm = BayesianMLPRegressor(hidden_layer_sizes=2, max_epochs=3, regularization=False,
                              random_state=0).fit(X, y)
    return {"fnn": fnn, "cnn": fit_acceleration_range(cnn, qdd),
            "wrapped": fit_acceleration_range(wrapped, qdd), "lm": lm}


def round_trip(model, folder):
    save_network(model, folder)
    return load_network(folder)


def inner(model):
    return getattr(model, "estimator_", model)


@pytest.mark.parametrize("kind", ["fnn", "cnn", "wrapped"])
def test_round_trip_keeps_predictions_std_and_domain(models, data, kind, tmp_path):
    model = models[kind]
    loaded = round_trip(model, tmp_path)
    X = data[0] * 1.5  # also outside the training range
    assert type(loaded) is type(model) and type(inner(loaded)) is type(inner(model))
    np.testing.assert_allclose(loaded.predict(X), model.predict(X), rtol=0, atol=1e-12)
    for a, b in zip(loaded.predict(X, return_std=True), model.predict(X, return_std=True),
                    strict=True):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
    net, ref = inner(loaded), inner(model)
    for attr in ("std_threshold_", "posterior_cov_", "output_noise_var_", "hessian_cholesky_",
                 "loss_curve_", "validation_rmse_"):
        np.testing.assert_array_equal(getattr(net, attr), getattr(ref, attr))
    for attr in ("gamma_", "alpha_", "beta_", "noise_std_", "n_epochs_", "stop_reason_",
                 "validation_score_", "n_train_rows_", "n_params_"):
        assert getattr(net, attr) == getattr(ref, attr)
    assert std_model(loaded) is net
    bound = acceleration_bound_of(model)
    assert (acceleration_bound_of(loaded) is None) == (bound is None)
    if bound is not None:
        np.testing.assert_array_equal(acceleration_bound_of(loaded), bound)
    assert plain_params(loaded) == plain_params(model)


def plain_params(model):
    """get_params without the estimator object, sequences as tuples (the loaded form)."""
    return {k: tuple(v) if isinstance(v, list) else v
            for k, v in model.get_params().items() if k != "estimator"}


def test_loaded_network_offers_what_the_compiled_simulator_lowers(models, tmp_path):
    from phantom_ctrl.sim.core.lowering import lower_network

    model = models["wrapped"]
    loaded = round_trip(model, tmp_path)
    net, ref = inner(loaded), inner(model)
    assert net.is_fitted and not net.single_output
    assert (net.n_features_in_, net.n_outputs_) == (ref.n_features_in_, ref.n_outputs_) == (9, 3)
    for a, b in zip(net.tanh_network().step_arguments(), ref.tanh_network().step_arguments(),
                    strict=True):
        np.testing.assert_array_equal(a, b)
    lowered = []
    for m in (model, loaded):
        sim = SimpleNamespace(residual_model=m, compensation=NoCompensation(),
                              plant=SimpleNamespace(nv=3), observers={}, separation_observer=None,
                              settings=SimpleNamespace(log_every=1, dt=1e-3))
        lowered.append(lower_network(sim))
    assert lowered[1].std and lowered[1].acc
    for name, a, b in zip(lowered[0]._fields, *lowered, strict=True):
        np.testing.assert_array_equal(a, b, err_msg=name)


def test_network_without_regularization_round_trips_without_posterior(models, data, tmp_path):
    model = models["lm"]
    loaded = round_trip(model, tmp_path)
    np.testing.assert_allclose(loaded.predict(data[0]), model.predict(data[0]), rtol=0, atol=1e-12)
    assert loaded.posterior_cov_ is None and loaded.std_threshold_ is None
    assert std_model(loaded) is None
    with pytest.raises(ModelError, match="regularization=False"):
        loaded.predict(data[0], return_std=True)


def test_files_are_plain_data_and_the_loaded_arrays_read_only(models, tmp_path):
    npz, yml = save_network(models["cnn"], tmp_path, name="cnn")
    assert (npz.name, yml.name) == ("cnn.npz", "cnn.yaml")
    with np.load(npz, allow_pickle=False) as arrays:
        assert all(arrays[k].dtype == np.float64 for k in arrays.files)
        assert {"W1", "W_direct", "posterior_cov_", "qdd_bound_"} <= set(arrays.files)
    doc = yaml.safe_load(yml.read_text(encoding="utf-8"))
    assert (doc["format"], doc["version"], doc["kind"]) == (FORMAT, VERSION,
                                                            "CascadeForwardRegressor")
    assert doc["network"]["layout"] == {"n_in": 6, "n_hidden": 3, "n_out": 3, "direct": True}
    loaded = load_network(tmp_path, name="cnn")
    for arr in (loaded.posterior_cov_, loaded.std_threshold_, loaded.tanh_network().W1):
        with pytest.raises(ValueError):
            arr[...] = 0.0


def test_joint_features_and_new_wrapper_attributes_are_carried_as_data(data, tmp_path):
    X, y = data
    X_joint = np.c_[X, np.random.default_rng(2).uniform(-1.0, 1.0, size=(X.shape[0], 6))]
    model = FeatureRegressor(BayesianMLPRegressor(**TINY), features=("x", "q", "tanh_qdot"),
                             joint_velocity_scale=0.05).fit(X_joint, y)
    model.span_ = np.array([0.5, 1.5])  # a float array fitted attribute added later
    loaded = round_trip(model, tmp_path)
    np.testing.assert_allclose(loaded.predict(X_joint), model.predict(X_joint), rtol=0,
                               atol=1e-12)
    np.testing.assert_array_equal(loaded.span_, model.span_)
    assert loaded.n_joints_ == model.n_joints_ == 3 and loaded.joint_velocity_scale == 0.05
    model.table_ = {"a": 1.0}
    with pytest.raises(ModelError, match="cannot be stored as data.*table_"):
        save_network(model, tmp_path / "other")


def _edit_npz(path, edit):
    with np.load(path, allow_pickle=False) as arrays:
        content = {k: arrays[k] for k in arrays.files}
    edit(content)
    np.savez(path, **content)


def _edit_yaml(path, edit):
    doc = yaml.safe_load(path.read_text(encoding="utf-8"))
    edit(doc)
    path.write_text(yaml.safe_dump(doc), encoding="utf-8")


def _nan(content):
    content["posterior_cov_"] = content["posterior_cov_"].copy()
    content["posterior_cov_"][0, 0] = np.nan


def _yaml_edit(edit):
    return None, edit, "yaml"


def _npz_edit(edit):
    return edit, None, "npz"


def _short_b2(content):
    content["b2"] = content["b2"][:2]


MALFORMED = {  # (npz edit, yaml edit, file named), message
    "missing key": (_npz_edit(lambda c: c.pop("W1")), "missing array 'W1'"),
    "wrong shape": (_npz_edit(lambda c: c.update(W2=c["W2"][:, :2])), "'W2' has shape"),
    "NaN": (_npz_edit(_nan), "'posterior_cov_' contains NaN"),
    "integer array": (_npz_edit(lambda c: c.update(b1=c["b1"].astype(int))), "not float"),
    "object array": (_npz_edit(lambda c: c.update(b1=np.array([{}], dtype=object))),
                     "readable"),
    "other format": (_yaml_edit(lambda d: d.update(format="other.network")),
                     "not a phantom_ctrl"),
    "other version": (_yaml_edit(lambda d: d.update(version=2)), "unsupported version 2"),
    "unknown kind": (_yaml_edit(lambda d: d.update(kind="NARXRegressor")),
                     "unknown model kind"),
    "shapes disagree": (_yaml_edit(lambda d: d["shapes"].update(W1=[9, 3])),
                        r"lists \[9, 3\]"),
    "shape against the layout": ((_short_b2, lambda d: d["shapes"].update(b2=[2]), "npz"),
                                 "for the layout"),
    "features unlike the network": (_yaml_edit(lambda d: d["features"]["params"].update(
        features=["x"])), "features do not fit"),
    "code in a fitted entry": (_yaml_edit(lambda d: d["network"]["fitted"].update(
        predict="os.system")), "'predict'"),
}


@pytest.mark.parametrize("case", list(MALFORMED))
def test_malformed_files_raise_model_error_naming_the_file(models, tmp_path, case):
    (npz_edit, yaml_edit, named), message = MALFORMED[case]
    npz, yml = save_network(models["wrapped"], tmp_path)
    if npz_edit is not None:
        _edit_npz(npz, npz_edit)
    if yaml_edit is not None:
        _edit_yaml(yml, yaml_edit)
    with pytest.raises(ModelError, match=message) as err:
        load_network(tmp_path)
    assert str(npz if named == "npz" else yml) in str(err.value)


def _write_npy(path):
    with path.open("wb") as f:
        np.save(f, np.zeros(3))


@pytest.mark.parametrize("write", [lambda p: p.write_bytes(b"PK\x03\x04 not a zip"), _write_npy],
                         ids=["garbage", "npy"])
def test_unreadable_arrays_raise_model_error_naming_the_file(models, tmp_path, write):
    npz, _ = save_network(models["fnn"], tmp_path)
    write(npz)
    with pytest.raises(ModelError, match="not a readable npz") as err:
        load_network(tmp_path)
    assert str(npz) in str(err.value)


def test_missing_file_raises_model_error_naming_it(models, tmp_path):
    npz, yml = save_network(models["fnn"], tmp_path)
    npz.unlink()
    with pytest.raises(ModelError, match="not found") as err:
        load_network(tmp_path)
    assert str(npz) in str(err.value)


@pytest.mark.parametrize("model", [NARXRegressor(), MLPRegressor()], ids=["narx", "sklearn_mlp"])
def test_other_model_kinds_are_refused(model, tmp_path):
    with pytest.raises(ModelError, match=f"{type(model).__name__}.*joblib"):
        save_network(model, tmp_path)
    wrapper = FeatureRegressor(model)
    wrapper.estimator_ = model  # as if fitted
    with pytest.raises(ModelError, match=f"{type(model).__name__}.*joblib"):
        save_network(wrapper, tmp_path)
    assert not list(tmp_path.iterdir())


def test_unfitted_network_is_refused(tmp_path):
    with pytest.raises(NotFittedError):
        save_network(BayesianMLPRegressor(), tmp_path)
