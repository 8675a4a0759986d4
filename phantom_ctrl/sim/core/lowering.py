"""Which simulations have a compiled form, and their components as plain arrays.

:func:`unsupported_reason` names the first component of a
:class:`~phantom_ctrl.sim.engine.Simulation` that the compiled loop cannot run (None if it can
run all of them); :func:`robot_arrays`, :func:`lower_observers`, :func:`lower_network` and
:func:`lower_disturbances` turn the supported components into the plain arrays the kernel
takes. See :mod:`phantom_ctrl.sim.core.compiled`.
"""

from __future__ import annotations

import importlib.util
from collections import namedtuple
from collections.abc import Sequence
from typing import Any

import numpy as np

from phantom_ctrl.controllers.base import is_compiled
from phantom_ctrl.controllers.compensation import compiled_source
from phantom_ctrl.disturbances.base import LoweringContext, lowering_reason
from phantom_ctrl.errors import ModelError, ShapeError
from phantom_ctrl.learning.domain import acceleration_alpha, acceleration_bound_of
from phantom_ctrl.learning.features import JOINT_FEATURES, feature_codes, is_feature_regressor
from phantom_ctrl.learning.network import NetLayout, std_work_size
from phantom_ctrl.learning.separation import std_model
from phantom_ctrl.model import rbd_kernels
from phantom_ctrl.model.friction import StribeckFriction
from phantom_ctrl.observers.base import compiled_classes, compiled_form
from phantom_ctrl.sensors import initial_sensor_state, is_sensed, sensor_arrays
from phantom_ctrl.sim.core.kernel import ClosedForm, NetworkArrays, NoNetwork, RigidBodyForm
from phantom_ctrl.sim.core.kernel_observers import ObserverLayout, layout_of, observer_layout

__all__ = ["unsupported_reason", "robot_forms", "robot_arrays", "lower_observers",
           "lower_disturbances", "lower_network", "initial_state", "RobotForms",
           "ObserverSet", "ForceArrays", "FixtureArrays", "RunState", "NetworkArrays",
           "ObserverLayout", "observer_layout", "layout_of", "is_builtin_layout"]

# slot[j] = row in ``hat`` of the estimate of the layout's classes[j], None when the run has no
# such observer (a tuple: which observers run is part of the loop's type, so a loop contains
# the code of its own observers only); comp = the row compensated; then the parameters each
# compiled observer class declares (the keys of ``compiled_absent``), and the run state: q, v,
# the torque and n = Ŝq̇ + ĝ of the last period, M̂⁻¹, the estimates, the null-space posture
# target, the sensors' state (last measured angles, velocity filter, command buffer;
# :mod:`phantom_ctrl.sensors`), the learned model's acceleration estimate (last velocity,
# filter; :mod:`phantom_ctrl.learning.domain`), then each observer class's ``compiled_state``.
# The parameters and state of an observer the run does not have are None: the loop never reads
# them, and its arguments then carry no placeholder arrays (unboxing each array argument is
# code in the loop's compiled entry point, which the first compilation pays: docs/design.md §6)
# The built-in layout: the classes registered when the package is imported. A run with an
# observer class registered later (a notebook's, a test's) gets a layout with that class
# appended, compiled like any other (in each process: :func:`is_builtin_layout`).
_BUILTIN = observer_layout(compiled_classes(), __name__)
ObserverSet = _BUILTIN.ObserverSet
RunState = _BUILTIN.RunState


def is_builtin_layout(ob: Any) -> bool:
    """Whether the ObserverSet has only the package's observer classes (cacheable code)."""
    return type(ob) is ObserverSet


def _layout_for(observers: Any) -> ObserverLayout:
    extra = [compiled_form(o) for o in observers]
    extra = [c for i, c in enumerate(extra) if c not in _BUILTIN.classes and c not in extra[:i]]
    return observer_layout(_BUILTIN.classes + tuple(extra)) if extra else _BUILTIN


# the task forces [N] and joint torques [N·m] per substep (external, internal), and the fixtures
# (None when the run has none: then the loop holds no fixture code; another compilation)
ForceArrays = namedtuple("ForceArrays", "F_ext F_int T_ext T_int fixtures")
# fixture j: kind 0 half-space (a = unit normal, off = p·n), kind 1 box (a, b = corners);
# stiffness k [N/m], damping d [N·s/m], whether its force is external
FixtureArrays = namedtuple("FixtureArrays", "kind a b off k d external")
# the compiled forms (ClosedForm | RigidBodyForm) of the plant, payload-free and estimate robots
RobotForms = namedtuple("RobotForms", "plant nominal estimate")


def _dummy_rigid_body() -> rbd_kernels.RigidBodyArrays:
    """A one-joint placeholder for the unused rigid-body slot of a closed-form robot."""
    eye = np.eye(3)
    body = rbd_kernels.pack_body([0.0, 0.0, 1.0], eye, np.zeros(3), [1.0], np.zeros(3), eye, [0.0])
    frame = rbd_kernels.pack_frame(np.zeros(3), eye, np.zeros(3), eye, np.zeros(3))
    return rbd_kernels.RigidBodyArrays(np.array([[-1, 0]]), body, np.eye(1), frame, True, 0)


def robot_arrays(robot: Any, closed_form: bool) -> ClosedForm | RigidBodyForm | None:
    """A robot's compiled form (ClosedForm or RigidBodyForm), or None if it has none.

    The PHANToM closed form if the robot follows it (and ``closed_form``), else its
    rigid-body arrays (verified against Pinocchio).
    """
    from phantom_ctrl.model.compiled_robot import CompiledRobotModel, rigid_body_arrays
    from phantom_ctrl.model.phantom_analytic import PhantomAnalyticModel

    if isinstance(robot, PhantomAnalyticModel):
        return ClosedForm(robot.parameter_vector, _dummy_rigid_body())
    if closed_form and robot.nv == 3:
        try:
            p = PhantomAnalyticModel(robot).parameter_vector
            return ClosedForm(p, _dummy_rigid_body())
        except ModelError:
            pass
    try:
        rb = robot.arrays if isinstance(robot, CompiledRobotModel) else rigid_body_arrays(robot)
    except ModelError:
        return None
    return RigidBodyForm(np.zeros(10), rb)


def robot_forms(sim: Any, strict: bool = False) -> RobotForms | None:
    """The compiled forms of the plant, the payload-free robot and the estimate's own robot.

    The plant must be a compiled backend (closed-form PHANToM or compiled rigid body); a
    Pinocchio-backend plant is compiled only when ``strict`` (``sim.engine: compiled``).
    Variants (rigid payload, perturbed or identified estimate) follow the plant's form.
    Returns None when the plant (or a variant) has no compiled form.
    """
    from phantom_ctrl.model.compiled_robot import CompiledRobotModel
    from phantom_ctrl.model.phantom_analytic import PhantomAnalyticModel

    top = sim.nominal if sim.nominal is not None else sim.plant
    if not strict and not isinstance(top, (PhantomAnalyticModel, CompiledRobotModel)):
        return None
    closed = isinstance(top, PhantomAnalyticModel) or (strict and top.nv == 3)
    plant = robot_arrays(sim.plant, closed)
    nominal = plant if sim.nominal is None else robot_arrays(sim.nominal, closed)
    own = sim.estimate.robot
    estimate = None if own is None else robot_arrays(own, closed)
    if plant is None or nominal is None or (own is not None and estimate is None):
        return None
    return RobotForms(plant, nominal, estimate)


def unsupported_reason(sim: Any, forms: RobotForms | None, strict: bool = False) -> str | None:
    """Why ``sim`` cannot run on the compiled loop, or None if it can."""
    if importlib.util.find_spec("numba") is None:
        return "numba is not installed"
    if forms is None:
        if not strict:
            return ("robot.backend: pinocchio evaluates every term with Pinocchio (set "
                    "robot.backend: auto or compiled)")
        return "the robot (or a model variant of it) has joints the compiled terms do not model"
    checks = (
        (sim.settings.integrator != "semi_implicit_euler", "only semi-implicit Euler is compiled"),
        (sim.friction is not None and not isinstance(sim.friction, StribeckFriction),
         "friction must be StribeckFriction"),
    )
    for failed, why in checks:
        if failed:
            return why
    return (_controller_reason(sim) or _observer_reason(sim) or _disturbance_reason(sim)
            or _network_reason(sim))


def _controller_reason(sim: Any) -> str | None:
    """Why the controller is not compiled (the contract of phantom_ctrl.controllers.base)."""
    c = sim.controller
    name = type(c).__name__
    owner: Any = next((k for k in type(c).__mro__ if "compiled_law" in vars(k)), None)
    if owner is None:
        return f"controller {name} is not compiled (it has no compiled_law)"
    if type(c).compute is not owner.compute:  # a subclass with its own law in Python only
        return f"controller {name} overrides compute but not compiled_law: it is not compiled"
    law = c.compiled_law(sim.plant.nv)
    if not is_compiled(law):
        return (f"controller {name}: no compiled step is registered for its law "
                f"{type(law).__name__} (@compiled_law)")
    return None


def _observer_reason(sim: Any) -> str | None:
    for name, o in sim.observers.items():
        cls = compiled_form(o)
        if cls is None:
            why = getattr(o, "not_compiled", None) or "it has no compiled step"
            return f"observer {name!r} ({type(o).__name__}): {why}"
    source = compiled_source(sim.compensation, list(sim.observers))
    return source if isinstance(source, str) else None


def _learned_models(sim: Any) -> list[Any]:
    """The learned τ_int models the run evaluates (compensation, logged residual)."""
    models = [sim.residual_model] if sim.residual_model is not None else []
    if _source(sim).learned:
        models.append(sim.compensation.model)
    return models


def _source(sim: Any) -> Any:
    """What the compiled loop subtracts (the compensation's compiled source)."""
    source = compiled_source(sim.compensation, list(sim.observers))
    assert not isinstance(source, str)  # unsupported_reason named it before lowering
    return source


def _network_and_features(model: Any) -> tuple[Any, tuple[str, ...], float, float]:
    """The inner network of a (feature-wrapped) model, its features, v0 [m/s] and v0q [rad/s]."""
    if is_feature_regressor(model, exact=True) and hasattr(model, "estimator_"):
        return (model.estimator_, tuple(model.features), float(model.velocity_scale),
                float(model.joint_velocity_scale))
    return model, ("x", "xdot"), 1.0, 1.0


def _feature_width(features: tuple[str, ...], n: int) -> int:
    """Number of network inputs of ``features``: 3 per task block, n per joint block."""
    return sum(n if f in JOINT_FEATURES else 3 for f in features)


def _network_reason(sim: Any) -> str | None:
    models = _learned_models(sim)
    if len({id(m) for m in models}) > 1:
        return "two different learned models are evaluated in Python"
    n = sim.plant.nv
    for model in models[:1]:
        # (imported here: it brings scikit-learn, and a run with a learned model has it)
        from phantom_ctrl.learning.bayesian import BayesianMLPRegressor

        m, features, _, _ = _network_and_features(model)
        if not isinstance(m, BayesianMLPRegressor) or not m.is_fitted:
            return (f"the learned model {type(m).__name__} is evaluated in Python (only the "
                    "fitted fNN/cNN of phantom_ctrl.learning are compiled)")
        width = _feature_width(features, n)
        if m.n_features_in_ != width or m.n_outputs_ != n or m.single_output:
            return (f"the learned model does not map its {width} features "
                    f"({', '.join(features)}, of {n} joints) to τ_int ({n})")
    return None


def lower_network(sim: Any) -> Any:
    """The learned model as NetworkArrays (NoNetwork, flags off and no arrays, when none)."""
    models = _learned_models(sim)
    n = sim.plant.nv
    compensate = _source(sim).learned
    log = sim.residual_model is not None
    names = list(sim.observers)
    sep = (names.index(sim.separation_observer or names[0]) if log and names else -1)
    if not models:
        flags = dict(compensate=False, log=False, sep=-1, clip=False, v0=1.0, v0q=1.0,
                     direct=False, std=False, acc=False, acc_alpha=1.0, acc_dt=1.0)
        return NoNetwork(**{name: flags.get(name) for name in NoNetwork._fields})
    inner, features, v0, v0q = _network_and_features(models[0])
    net = inner.tanh_network()
    codes = feature_codes(features)
    direct = net.W_direct is not None
    std = log and std_model(inner) is not None
    Sigma = inner.posterior_cov_ if std else None
    bound = acceleration_bound_of(inner) if std else None
    acc_dt = sim.settings.log_every * sim.settings.dt  # the log rows' period [s]
    n_h, n_in = net.W1.shape
    layout = NetLayout(n_in, n_h, n, direct)
    return NetworkArrays(compensate, log, sep, codes, bool(net.clip), v0, v0q, direct,
                         net.x_offset, net.x_gain,
                         net.W1, net.b1, net.W2, net.b2,
                         net.W_direct if direct else np.zeros((n, net.W1.shape[1])),
                         net.y_gain, net.y_offset, bool(std),
                         np.asarray(Sigma) if std else np.zeros((1, 1)),
                         np.asarray(inner.output_noise_var_) if std else np.zeros(n),
                         np.asarray(inner.std_threshold_) if std else np.full(n, np.inf),
                         np.zeros(std_work_size(layout)), bound is not None,
                         bound if bound is not None else np.full(n, np.inf),
                         acceleration_alpha(acc_dt), float(acc_dt))


def _disturbance_reason(sim: Any) -> str | None:
    return next((r for d in sim.disturbances
                 if (r := lowering_reason(d, sim.trajectory)) is not None), None)


def lower_observers(
    sim: Any, M0: np.ndarray, const: bool
) -> tuple[Any, tuple[str, ...]]:
    """The observers as an ObserverSet (absent ones' parameters None), with their logged names.

    Args:
        sim: The simulation.
        M0: The estimate's M̂ at the initial states, (B, n, n) [kg·m²].
        const: Whether M̂ is constant (then the discretisations are precomputed).

    Raises:
        GainError: If an observer is unstable at dt (e.g. an explicit NDOB; at the initial M̂
            when it varies): a build-time error, before any period runs.
    """
    n, dt = sim.plant.nv, sim.settings.dt
    layout = _layout_for(sim.observers.values())
    fields: dict = {}
    for cls in layout.classes:
        fields.update(dict.fromkeys(cls.compiled_absent(n)))
    slot: list[int | None] = [None] * len(layout.classes)
    A0 = np.linalg.inv(M0)
    for i, o in enumerate(sim.observers.values()):
        slot[layout.classes.index(compiled_form(o))] = i
        fields.update(o.compiled_parameters(A0, M0, const, dt))
    names = tuple(f"tau_hat_{name}" for name in sim.observers)
    return layout.ObserverSet(slot=tuple(slot), comp=_source(sim).observer, **fields), names


def initial_state(
    q: np.ndarray, v: np.ndarray, n0: np.ndarray, M0: np.ndarray, home: np.ndarray, ob: Any,
    n_obs: int, sensors: Any = None
) -> Any:
    """Run state at t = 0 as each observer's ``reset`` sets it (every estimate zero).

    The state of an observer the run does not have is None.

    The observers start from the measured state (q, v unchanged without sensors).

    Args:
        q: Initial positions (B, n) [rad].
        v: Initial velocities (B, n) [rad/s].
        n0: The estimate's Ŝ q̇ + ĝ there (B, n) [N·m].
        M0: The estimate's M̂ there (B, n, n) [kg·m²].
        home: The null-space posture target of every run (B, n) [rad].
        ob: The ObserverSet.
        n_obs: Number of observers.
        sensors: The sensor model (None or NoSensors: exact sensing).
    """
    B, n = q.shape
    params = ob._asdict()
    if sensors is None:
        sensors = sensor_arrays(None, n, 1.0, 0)
    qm, vm, buffer = initial_sensor_state(sensors, q, v)
    if not is_sensed(sensors):
        qm, vm = q, v
    state = dict(q=q.copy(), v=v.copy(), tau=np.zeros_like(q), n=n0.copy(),
                 A=np.linalg.inv(M0), hat=np.zeros((n_obs, B, n)), home=home.copy(),
                 sn_q=qm.copy(), sn_v=vm.copy(), sn_buf=buffer, nn_v=np.zeros_like(q),
                 nn_a=np.zeros_like(q))
    layout = layout_of(ob)
    for cls, row in zip(layout.classes, ob.slot, strict=True):
        state.update(cls.compiled_state(qm, vm, M0, params) if row is not None
                     else dict.fromkeys(layout.state_keys[cls]))
    return layout.RunState(**state)


def _profile(arrays: list[np.ndarray], B: int, width: int) -> np.ndarray:
    """Sum of (KS | 1, B | 1, width) profiles, keeping length-1 axes where all agree."""
    if not arrays:
        return np.zeros((1, 1, width))
    for a in arrays:
        if a.shape[1] not in (1, B) or a.shape[2] != width:
            raise ShapeError(f"a disturbance gives {a.shape[1]} runs of {a.shape[2]} values; "
                             f"the simulation has {B} runs of {width}")
    shape = np.broadcast_shapes(*(a.shape for a in arrays))
    out = np.zeros(shape)
    for a in arrays:
        out += a
    return np.ascontiguousarray(out)


def lower_disturbances(
    disturbances: Sequence[Any], K: int, B: int, n: int, settings: Any,
    trajectory: Any = None,
) -> Any:
    """Each disturbance's compiled form at the substep times t_k + s·h.

    :meth:`~phantom_ctrl.disturbances.base.CompiledDisturbance.lowered`: the profiles summed
    by kind and by external / internal, the fixtures as parameters.
    """
    S, dt = settings.substeps, settings.dt
    ts = (np.arange(K)[:, None] * dt + np.arange(S)[None] * (dt / S)).reshape(-1)
    context = LoweringContext(ts, trajectory)
    F: dict[bool, list[np.ndarray]] = {True: [], False: []}
    T: dict[bool, list[np.ndarray]] = {True: [], False: []}
    fixtures = []
    for d in disturbances:
        low = d.lowered(context)
        if low.kind == "fixture":
            fixtures.append(d)
        else:
            (F if low.kind == "task_force" else T)[d.external].append(low.profile)
    return ForceArrays(
        _profile(F[True], B, 3), _profile(F[False], B, 3), _profile(T[True], B, n),
        _profile(T[False], B, n), _fixture_arrays(fixtures) if fixtures else None)


def _fixture_arrays(fixtures: list[Any]) -> Any:
    nf = len(fixtures)
    a, b, off = np.zeros((nf, 3)), np.zeros((nf, 3)), np.zeros(nf)
    kinds = np.zeros(nf, dtype=np.int64)
    for j, f in enumerate(fixtures):
        kinds[j], a[j], b[j], off[j] = f.geometry()
    return FixtureArrays(kinds, a, b, off, np.array([f.stiffness for f in fixtures], dtype=float),
                         np.array([f.damping for f in fixtures], dtype=float),
                         np.array([f.external for f in fixtures], dtype=np.bool_))
