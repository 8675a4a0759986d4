"""A fitted network saved as plain data, so that loading a folder runs none of its code.

:func:`save_network` writes two files into a folder: ``<name>.npz``, the float arrays
(``np.savez``), and ``<name>.yaml``, what they mean::

    format: phantom_ctrl.network
    version: 1
    kind: FeatureRegressor          # the outer class: a network kind or FeatureRegressor
    arrays: network.npz
    features:                       # only for a FeatureRegressor: get_params(), fitted
      params: {features: [x, xdot, tanh_xdot], velocity_scale: 0.005, ...}
      fitted: {n_joints_: 0}        # scalars; float arrays in the npz as features.<name>
      fitted_arrays: []
    network:
      kind: BayesianMLPRegressor    # or CascadeForwardRegressor
      params: {hidden_layer_sizes: 12, max_epochs: 1000, ...}             # get_params()
      layout: {n_in: 9, n_hidden: 12, n_out: 3, direct: false}
      single_output: false          # fitted on a 1-d target
      fitted: {gamma_: 41.2, alpha_: 0.01, stop_reason_: max_epochs, ...}  # scalars, null
      fitted_arrays: [loss_curve_, posterior_cov_, std_threshold_, qdd_bound_, ...]
    shapes: {x_offset: [9], W1: [12, 9], ...}   # every array of the npz
    units: {...}                    # notes

The network arrays are the fields of :class:`~phantom_ctrl.learning.network.TanhNetwork`.
:func:`load_network` reads with ``np.load(..., allow_pickle=False)`` and ``yaml.safe_load``,
checks format, version, shapes and finiteness, and sets the fitted attributes on a new instance
of a class from a fixed table: nothing of the folder is unpickled, imported or evaluated.
Other model kinds (NARX, scikit-learn MLPs) are stored with joblib.
"""

from __future__ import annotations

import zipfile
from pathlib import Path
from typing import Any, cast

import numpy as np
import yaml

from phantom_ctrl.errors import ConfigError, ModelError, NotFittedError, PhantomCtrlError
from phantom_ctrl.learning.bayesian import BayesianMLPRegressor
from phantom_ctrl.learning.cascade import CascadeForwardRegressor
from phantom_ctrl.learning.features import FeatureRegressor
from phantom_ctrl.learning.mapminmax import MapMinMax
from phantom_ctrl.learning.network import NetLayout

__all__ = ["FORMAT", "VERSION", "save_network", "load_network"]

FORMAT = "phantom_ctrl.network"
VERSION = 1
_NETWORKS: dict[str, type[BayesianMLPRegressor]] = {
    cls.__name__: cls for cls in (BayesianMLPRegressor, CascadeForwardRegressor)}
_NET_ARRAYS = ("x_offset", "x_gain", "W1", "b1", "W2", "b2", "W_direct", "y_gain", "y_offset")
# attributes rebuilt from the network arrays and the layout, not stored
_DERIVED = frozenset({"coefs_", "intercepts_", "direct_coef_", "x_map_", "y_map_", "n_params_",
                      "n_features_in_", "n_outputs_"})
_REQUIRED = ("gamma_", "alpha_", "beta_", "noise_std_", "n_epochs_", "loss_curve_",
             "stop_reason_", "n_train_rows_", "hessian_cholesky_", "posterior_cov_",
             "output_noise_var_", "std_threshold_")
_WRAPPER_PREFIX = "features."
_UNITS = {
    "inputs": "x_offset, x_gain in input units: x [m], xdot [m/s], q [rad], qdot [rad/s], "
              "tanh features [-]; x~ = (x - x_offset) / x_gain (0 where x_gain = 0)",
    "weights": "W1, b1, W2, b2, W_direct act on scaled values [-]",
    "outputs": "y = y_gain * y~ + y_offset; y_gain, y_offset, std_threshold_, validation_rmse_ "
               "[N·m], output_noise_var_ [N·m²]",
    "posterior": "posterior_cov_, hessian_cholesky_ in the packed weight order of NetLayout",
    "domain": "qdd_bound_: training acceleration range per joint [rad/s²]",
    "features": "velocity_scale [m/s], joint_velocity_scale [rad/s]"}


class _Flow(list):
    """A list written in YAML flow style (``[3, 9]``) by ``_Dumper``."""


class _Dumper(yaml.SafeDumper):
    """The SafeDumper, with :class:`_Flow`."""


_Dumper.add_representer(_Flow, lambda dumper, value: dumper.represent_sequence(
    "tag:yaml.org,2002:seq", value, flow_style=True))


class _NotData(Exception):
    """A value that is neither a scalar nor a float array."""


def _paths(folder: Path | str, name: str) -> tuple[Path, Path]:
    if not name or Path(name).name != name:
        raise ConfigError(f"name must be a plain file stem, got {name!r}")
    folder = Path(folder)
    return folder / f"{name}.npz", folder / f"{name}.yaml"


def _scalar(value: Any) -> Any:
    """``value`` as a YAML scalar (None, bool, int, float, str)."""
    if value is None or isinstance(value, bool | str):
        return value
    for kinds, plain in ((np.bool_, bool), (int | np.integer, int), (float | np.floating, float)):
        if isinstance(value, kinds):
            return plain(value)
    raise _NotData(type(value).__name__)


def _params(est: Any, what: str) -> dict[str, Any]:
    """Constructor parameters as YAML data (a sequence becomes a list)."""
    out: dict[str, Any] = {}
    for key, value in est.get_params(deep=False).items():
        if key == "estimator":
            continue
        if key == "random_state" and isinstance(value, np.random.Generator):
            value = None  # only a refit draws from it
        try:
            out[key] = (_Flow(_scalar(v) for v in value) if isinstance(value, list | tuple)
                        else _scalar(value))
        except _NotData as exc:
            raise ModelError(f"{what} cannot be stored as data: parameter {key!r} is a {exc}; "
                             "store it with joblib instead") from None
    return out


def _fitted(
    est: Any, skip: frozenset[str], prefix: str, arrays: dict[str, np.ndarray], what: str
) -> tuple[dict[str, Any], list[str]]:
    """Fitted attributes (ending in ``_``): scalars for the YAML, float arrays into ``arrays``."""
    scalars: dict[str, Any] = {}
    names: list[str] = []
    for key, value in vars(est).items():
        if not key.endswith("_") or key.startswith("_") or key in skip:
            continue
        if isinstance(value, np.ndarray) and np.issubdtype(value.dtype, np.floating):
            arrays[prefix + key] = np.array(value)
            names.append(key)
            continue
        try:
            scalars[key] = _scalar(value)
        except _NotData as exc:
            raise ModelError(f"{what} cannot be stored as data: fitted attribute {key!r} is a "
                             f"{exc} (scalars and float arrays only)") from None
    return scalars, names


def _network_section(net: Any, arrays: dict[str, np.ndarray]) -> dict[str, Any]:
    kind = type(net).__name__
    if _NETWORKS.get(kind) is not type(net):
        raise ModelError(f"a {kind} cannot be stored as data (only {', '.join(_NETWORKS)}, "
                         "bare or in a FeatureRegressor); store it with joblib instead")
    if not net.is_fitted:
        raise NotFittedError(f"{kind} is not fitted; there is nothing to store")
    tanh = net.tanh_network()
    for key in _NET_ARRAYS:
        if getattr(tanh, key) is not None:
            arrays[key] = np.array(getattr(tanh, key), dtype=float)
    layout = net._layout
    fitted, fitted_arrays = _fitted(net, _DERIVED, "", arrays, kind)
    return {"kind": kind, "params": _params(net, kind),
            "layout": {"n_in": layout.n_in, "n_hidden": layout.n_hidden,
                       "n_out": layout.n_out, "direct": layout.direct},
            "single_output": net.single_output, "fitted": fitted,
            "fitted_arrays": _Flow(fitted_arrays)}


def save_network(model: Any, folder: Path | str, name: str = "network") -> list[Path]:
    """Write a fitted network as ``folder/<name>.npz`` and ``folder/<name>.yaml``.

    Args:
        model: A fitted :class:`BayesianMLPRegressor` or :class:`CascadeForwardRegressor`,
            bare or in a fitted :class:`FeatureRegressor`.
        folder: Output folder (created if missing; existing files of ``name`` are replaced).
        name: File stem.

    Returns:
        The two paths written, ``[npz, yaml]``.

    Raises:
        ModelError: For another model kind, or an attribute that is not a scalar or a float
            array.
        NotFittedError: Before ``fit``.
    """
    npz_path, yaml_path = _paths(folder, name)
    arrays: dict[str, np.ndarray] = {}
    doc: dict[str, Any] = {"format": FORMAT, "version": VERSION, "kind": type(model).__name__,
                           "arrays": npz_path.name}
    net = model
    if type(model) is FeatureRegressor:
        if not hasattr(model, "estimator_"):
            raise NotFittedError("FeatureRegressor is not fitted; there is nothing to store")
        fitted, names = _fitted(model, frozenset({"estimator_"}), _WRAPPER_PREFIX, arrays,
                                "FeatureRegressor")
        doc["features"] = {"params": _params(model, "FeatureRegressor"), "fitted": fitted,
                           "fitted_arrays": _Flow(names)}
        net = model.estimator_
    doc["network"] = _network_section(net, arrays)
    doc["shapes"] = {key: _Flow(a.shape) for key, a in arrays.items()}
    doc["units"] = dict(_UNITS)
    npz_path.parent.mkdir(parents=True, exist_ok=True)
    np.savez(npz_path, **cast(dict[str, Any], arrays))  # keys are never 'allow_pickle'
    header = f"# A phantom_ctrl network; arrays in {npz_path.name} (phantom_ctrl.learning.store)\n"
    text = yaml.dump(doc, Dumper=_Dumper, sort_keys=False, allow_unicode=True, width=100)
    yaml_path.write_text(header + text, encoding="utf-8")
    return [npz_path, yaml_path]


def _read_yaml(path: Path) -> dict[str, Any]:
    if not path.is_file():
        raise ModelError(f"network file not found: {path}")
    try:
        doc = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (yaml.YAMLError, UnicodeDecodeError):
        raise ModelError(f"network file {path} is not valid YAML") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise ModelError(f"{path}: not a {FORMAT} file (missing 'format: {FORMAT}')")
    if (version := doc.get("version")) != VERSION:
        raise ModelError(f"{path}: unsupported version {version!r} (expected {VERSION})")
    kind = doc.get("kind")
    if kind != "FeatureRegressor" and kind not in _NETWORKS:
        raise ModelError(f"{path}: unknown model kind {kind!r}; known: "
                         f"{', '.join(('FeatureRegressor', *_NETWORKS))}")
    return doc


def _read_npz(path: Path) -> dict[str, np.ndarray]:
    """Every array of the npz, read-only; each must be a finite float array."""
    if not path.is_file():
        raise ModelError(f"network arrays not found: {path}")
    try:
        data = np.load(path, allow_pickle=False)
        if not isinstance(data, np.lib.npyio.NpzFile):
            raise ValueError("a single .npy array, not an npz archive")
        with data:
            arrays = {key: np.array(data[key]) for key in data.files}
    except (ValueError, OSError, EOFError, zipfile.BadZipFile) as exc:  # incl. object arrays
        raise ModelError(f"{path}: not a readable npz of plain arrays ({exc})") from None
    for key, a in arrays.items():
        if not np.issubdtype(a.dtype, np.floating):
            raise ModelError(f"{path}: array {key!r} has dtype {a.dtype}, not float")
        if not np.all(np.isfinite(a)):
            raise ModelError(f"{path}: array {key!r} contains NaN or inf")
        a.setflags(write=False)
    return arrays


def _section(doc: dict[str, Any], key: str, src: Path) -> dict[str, Any]:
    value = doc.get(key)
    if not isinstance(value, dict):
        raise ModelError(f"{src}: missing or malformed section {key!r}")
    return value


def _layout(section: dict[str, Any], src: Path) -> NetLayout:
    raw = _section(section, "layout", src)
    sizes = [raw.get(k) for k in ("n_in", "n_hidden", "n_out")]
    if not all(type(s) is int and s > 0 for s in sizes) or type(raw.get("direct")) is not bool:
        raise ModelError(f"{src}: malformed network.layout {raw!r}")
    return NetLayout(raw["n_in"], raw["n_hidden"], raw["n_out"], raw["direct"])


def _expected_shapes(layout: NetLayout, n_epochs: int) -> dict[str, tuple[int, ...]]:
    """The shape every known array of the network must have."""
    n_in, n_h, n_out, n_p = layout.n_in, layout.n_hidden, layout.n_out, layout.n_params
    return {"x_offset": (n_in,), "x_gain": (n_in,), "W1": (n_h, n_in), "b1": (n_h,),
            "W2": (n_out, n_h), "b2": (n_out,), "W_direct": (n_out, n_in), "y_gain": (n_out,),
            "y_offset": (n_out,), "loss_curve_": (n_epochs + 1,),
            "hessian_cholesky_": (n_p, n_p), "posterior_cov_": (n_p, n_p),
            "output_noise_var_": (n_out,), "std_threshold_": (n_out,),
            "validation_rmse_": (n_out,), "qdd_bound_": (n_out,)}


def _check_arrays(
    shapes: dict[str, Any], arrays: dict[str, np.ndarray], layout: NetLayout, n_epochs: int,
    paths: tuple[Path, Path],
) -> None:
    """The npz holds exactly the arrays the YAML lists, with the shapes the layout implies."""
    npz, src = paths
    missing, extra = sorted(set(shapes) - set(arrays)), sorted(set(arrays) - set(shapes))
    if missing or extra:
        raise ModelError(f"{npz}: missing array {missing[0]!r}" if missing else
                         f"{npz}: unexpected array {extra[0]!r} (not in {src}'s shapes)")
    expected = _expected_shapes(layout, n_epochs)
    for key, a in arrays.items():
        if list(a.shape) != shapes[key]:
            raise ModelError(f"{npz}: array {key!r} has shape {a.shape}, but {src} lists "
                             f"{shapes[key]!r}")
        if a.shape != expected.get(key, a.shape):
            raise ModelError(f"{npz}: array {key!r} has shape {a.shape}, expected "
                             f"{expected[key]} for the layout")


def _set_fitted(
    est: Any, section: dict[str, Any], arrays: dict[str, np.ndarray], prefix: str,
    src: Path, npz: Path,
) -> None:
    fitted, names = section.get("fitted", {}), section.get("fitted_arrays", [])
    if not isinstance(fitted, dict) or not isinstance(names, list):
        raise ModelError(f"{src}: malformed 'fitted' or 'fitted_arrays'")
    for key, value in fitted.items():
        if not _settable(key) or not isinstance(value, None | bool | int | float | str):
            raise ModelError(f"{src}: fitted entry {key!r}: {value!r} is not a fitted scalar")
        setattr(est, key, value)
    for key in names:
        if not _settable(key):
            raise ModelError(f"{src}: fitted_arrays entry {key!r} is not a fitted attribute")
        if prefix + key not in arrays:
            raise ModelError(f"{npz}: missing array {prefix + key!r}")
        setattr(est, key, arrays[prefix + key])


def _settable(key: Any) -> bool:
    """Whether ``key`` names a stored fitted attribute (public, ending in ``_``, not rebuilt)."""
    return (isinstance(key, str) and key.isidentifier() and key.endswith("_")
            and not key.startswith("_") and key not in _DERIVED and key != "estimator_")


def _build(cls: Any, params: Any, src: Path, **extra: Any) -> Any:
    """A new ``cls`` from the YAML's constructor parameters (a list becomes a tuple)."""
    if not isinstance(params, dict) or not all(isinstance(k, str) for k in params):
        raise ModelError(f"{src}: missing or malformed 'params' of {cls.__name__}")
    params = {k: tuple(v) if isinstance(v, list) else v for k, v in params.items()}
    try:
        return cls(**params, **extra)
    except (TypeError, ValueError) as exc:  # an unknown parameter, or ConfigError
        raise ModelError(f"{src}: parameters of {cls.__name__} rejected: {exc}") from None


def _load_net(
    doc: dict[str, Any], arrays: dict[str, np.ndarray], src: Path, npz: Path
) -> BayesianMLPRegressor:
    section = _section(doc, "network", src)
    kind = section.get("kind")
    cls = _NETWORKS.get(kind) if isinstance(kind, str) else None
    if cls is None:
        raise ModelError(f"{src}: unknown network kind {kind!r}; known: "
                         f"{', '.join(_NETWORKS)}")
    net, layout = _build(cls, section.get("params"), src), _layout(section, src)
    if (net._n_hidden(), bool(net.direct_connection)) != (layout.n_hidden, layout.direct):
        raise ModelError(f"{src}: network.layout {layout} disagrees with its params")
    fitted, names = section.get("fitted") or {}, section.get("fitted_arrays") or []
    missing = [k for k in _REQUIRED if k not in fitted and k not in names]
    n_epochs = fitted.get("n_epochs_")
    if missing or type(n_epochs) is not int or n_epochs < 0:
        raise ModelError(f"{src}: network.fitted lacks {missing or 'a valid n_epochs_'}")
    _check_arrays(_section(doc, "shapes", src), arrays, layout, n_epochs, (npz, src))
    if ("W_direct" in arrays) != layout.direct:
        raise ModelError(f"{npz}: W_direct must be present exactly for a direct connection")
    _set_network(net, layout, arrays)
    _set_fitted(net, section, arrays, "", src, npz)
    net._y_1d = bool(section.get("single_output"))
    return net


def _frozen(a: np.ndarray) -> np.ndarray:
    out = np.array(a, dtype=float)
    out.setflags(write=False)
    return out


def _set_network(net: BayesianMLPRegressor, layout: NetLayout, a: dict[str, np.ndarray]) -> None:
    """The attributes :meth:`BayesianMLPRegressor._store` sets from the packed weights."""
    out_cols = [a["W2"], a["b2"][:, None]] + ([a["W_direct"]] if layout.direct else [])
    w = _frozen(np.concatenate([np.hstack([a["W1"], a["b1"][:, None]]).ravel(),
                                np.hstack(out_cols).ravel()]))
    net._layout, net._w = layout, w
    w1b, w2b = layout.unpack(w)
    n_h = layout.n_hidden
    net.coefs_ = [_frozen(w1b[:, :-1].T), _frozen(w2b[:, :n_h].T)]
    net.intercepts_ = [_frozen(w1b[:, -1]), _frozen(w2b[:, n_h])]
    net.direct_coef_ = _frozen(w2b[:, n_h + 1 :].T) if layout.direct else None
    net.x_map_ = MapMinMax(offset=a["x_offset"], gain=a["x_gain"])
    net.y_map_ = MapMinMax(offset=a["y_offset"], gain=a["y_gain"])
    net.n_params_, net.n_features_in_, net.n_outputs_ = layout.n_params, layout.n_in, layout.n_out


def load_network(folder: Path | str, name: str = "network") -> Any:
    """Read a network that :func:`save_network` wrote, without running anything of the folder.

    Args:
        folder: The folder holding ``<name>.npz`` and ``<name>.yaml``.
        name: File stem.

    Returns:
        The fitted model: a :class:`BayesianMLPRegressor` (or :class:`CascadeForwardRegressor`),
        in a :class:`FeatureRegressor` if it was saved in one. Its arrays are read-only.

    Raises:
        ModelError: If a file is missing, unreadable, of another format or version, or has a
            missing, mis-shaped or non-finite array; the message names the file.
    """
    npz, src = _paths(folder, name)
    doc = _read_yaml(src)
    arrays = _read_npz(npz)
    net = _load_net(doc, arrays, src, npz)
    if doc["kind"] != "FeatureRegressor":
        wrapped = any(key.startswith(_WRAPPER_PREFIX) for key in arrays)
        if wrapped or doc["kind"] != type(net).__name__:
            raise ModelError(f"{src}: kind {doc['kind']!r} disagrees with its sections")
        return net
    section = _section(doc, "features", src)
    inner = _build(type(net), doc["network"]["params"], src)
    model = _build(FeatureRegressor, section.get("params"), src, estimator=inner)
    _set_fitted(model, section, arrays, _WRAPPER_PREFIX, src, npz)
    model.estimator_ = net
    try:  # the features of one state [x, ẋ (, q, q̇)] must fit the network's inputs
        model.predict(np.zeros((1, 6 + 2 * int(getattr(model, "n_joints_", 0)))))
    except (PhantomCtrlError, ValueError, ZeroDivisionError) as exc:
        raise ModelError(f"{src}: the features do not fit the network: {exc}") from None
    return model
