"""The estimator online: observer + learned model + task-space mapping for your own 1 kHz loop.

A real robot's control loop reads the joint angles, computes and sends a torque, every
period. :class:`Estimator` turns that stream into the external torque and force the paper
separates (docs/algorithms.md, "separation")::

    est = Estimator.from_config("configs/framework.yaml", model="out/framework/model.joblib")
    for each period k:
        q = robot.read()                     # [rad]
        tau = my_controller(q)               # [N·m]
        robot.write(tau)
        e = est.update(t, q, tau)            # e.tau_ext [N·m], e.F_ext [N]

Per call: the velocity (given, or the backward difference of the angles through a
first-order filter), the estimate model's terms at (q, v), the observer's update with the
torque of the previous call (the same compiled step as the simulator's loop, so a log
replayed through it reproduces the simulator's online estimate), the network NN(x, ẋ),
τ̂_ext = τ̂_observer − NN and the end-effector force F̂_ext [N] with Jᵀ F̂ = τ̂_ext, damped
least squares (J Jᵀ + λ² I) F̂ = J τ̂_ext. All of it is one compiled call on arrays prepared
when the estimator is built.
"""

from __future__ import annotations

from collections import namedtuple
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numba import types
from numba.experimental import structref

from phantom_ctrl.errors import ConfigError, ShapeError
from phantom_ctrl.jit import compile_level, compiled_entry, njit
from phantom_ctrl.learning.domain import acceleration_alpha
from phantom_ctrl.learning.force import DEFAULT_DAMPING, DEFAULT_THRESHOLD, task_force_step
from phantom_ctrl.learning.separation import separate_into
from phantom_ctrl.sensors import SensorsCfg, measure_step, sensor_arrays
from phantom_ctrl.sim.core.kernel import (
    T_F_LOG,
    T_TMP,
    V_QM,
    V_TAU_PLANT,
    Estimation,
    estimation_step,
    learned_signals,
    loop_workspace,
    robot_terms,
    terms_arrays,
)

__all__ = ["Estimator", "Estimate", "ESTIMATOR_KEYS"]

#: The config sections the estimator reads (a sim or framework ``base`` config, or a learn
#: config; other sections are ignored).
ESTIMATOR_KEYS = ("robot", "estimate", "observers", "sim", "sensors")


@dataclass(frozen=True)
class Estimate:
    """One period's estimate.

    Attributes:
        t: Time of the sample [s].
        tau_observer: The observer's lumped disturbance τ̂ (internal + external) [N·m].
        tau_nn: The learned internal disturbance NN(x, ẋ) [N·m] (zeros without a model).
        tau_ext: The separated external torque τ̂_observer − NN [N·m].
        F_ext: The external end-effector force [N] (task frame) with Jᵀ F = τ_ext.
        v: The joint velocity used [rad/s] (given, or estimated from the angles).
        tau_nn_std: The network's predictive std [N·m] (zeros for a model without one).
        out_of_domain: Per joint, whether the sample is out of the model's domain: the std
            above the model's calibrated threshold, or the acceleration above its training
            range (:mod:`phantom_ctrl.learning.domain`).
        qdd: The joint acceleration the check used [rad/s²]: the velocity differenced and
            low-pass filtered (zeros when the model carries no training acceleration range).
        out_of_domain_std: Per joint, whether the std is above its threshold.
        out_of_domain_acc: Per joint, whether |q̈| is above the training range.
        missed: Control periods missed just before this sample (its stamp more than 1.5
            periods after the previous one's).
    """

    t: float
    tau_observer: np.ndarray
    tau_nn: np.ndarray
    tau_ext: np.ndarray
    F_ext: np.ndarray
    v: np.ndarray
    tau_nn_std: np.ndarray
    out_of_domain: np.ndarray
    qdd: np.ndarray
    out_of_domain_std: np.ndarray
    out_of_domain_acc: np.ndarray
    missed: int = 0


_new_estimate = object.__new__


@structref.register
class _BundleType(types.StructRef):
    """The compiled type of :class:`_Bundle`, one per set of field types."""

    def preprocess_fields(self, fields: Any) -> tuple:
        return tuple((name, types.unliteral(typ)) for name, typ in fields)


class _Bundle(structref.StructRefProxy):
    """The estimator's arrays as one compiled object: one argument to pass per call.

    A structure whose type Numba can write to its on-disk cache (a jitclass cannot), so a new
    process loads the compiled step instead of compiling it again.
    """


#: The estimator's lowered components (:mod:`phantom_ctrl.sim.core.lowering`): the loop's
#: estimation half, and the step's settings.
Parts = Estimation
Settings = namedtuple("Settings", "dt force sep meas add_g")
#: The bundle's fields: the parts, the state, scratch and terms, and the step's settings.
_FIELDS = ("parts", "state", "ws", "rw", "T", "settings")
structref.define_proxy(_Bundle, _BundleType, list(_FIELDS))


@njit(cache=True)
def _compiled_bundle(parts, state, ws, rw, T, settings):  # pragma: no cover - compiled
    """The :class:`_Bundle` of these fields (built by compiled code: its type is cached)."""
    return _Bundle(parts, state, ws, rw, T, settings)


#: The same fields as a plain record, for the step run as Python (the JIT disabled), where a
#: structure proxy cannot be built.
_PlainBundle = namedtuple("_PlainBundle", ["parts", "state", "ws", "rw", "T", "settings"])
assert _PlainBundle._fields == _FIELDS


_F64 = np.dtype(np.float64)


def _exact(a: Any, n: int) -> bool:
    """Whether ``a`` is a contiguous float64 array of n values (the compiled step's type)."""
    return type(a) is np.ndarray and a.dtype is _F64 and a.shape == (n,) and a.strides == (8,)


def _bundle(*fields: Any) -> Any:
    """The estimator's bundle: compiled, or a plain record when the JIT is disabled."""
    from numba.core.config import DISABLE_JIT

    return _PlainBundle(*fields) if DISABLE_JIT else _compiled_bundle(*fields)


@njit(cache=True)
def _step(e, k, q_in, v_in, have_v, tau_cmd, out):  # pragma: no cover - compiled
    """One period: velocity, terms, observer (with the previous torque), NN, separation, force.

    ``out`` rows: τ̂_observer, NN, τ̂_ext, v, F̂ (first three entries of row 4), std of NN,
    q̈ of the domain check, its flags (std, acceleration, either).
    """
    if k < 0:  # a call that only compiles the step
        return
    st, ws, T = e.state, e.ws, e.T
    # (separately: one five-way unpacking of these fields lost the writes into the state's
    # arrays under Numba 0.68.1; tests/test_estimator.py replays the loop's estimate exactly)
    p, c = e.parts, e.settings
    q, v = st.q[0], st.v[0]
    n = q.shape[0]
    for i in range(n):
        q[i] = q_in[i]
    if have_v:
        for i in range(n):
            v[i] = v_in[i]
    else:
        measure_step(p.se, k, c.dt, q, v, (st.sn_q[0], st.sn_v[0]), (ws.v[V_QM], v))
    robot_terms(p.rp, q, v, T, e.rw.plant, True)
    tau_in = ws.v[V_TAU_PLANT]  # the torque as the observers take it
    for i in range(n):
        tau_in[i] = tau_cmd[i] + (T.g[i] if c.add_g else 0.0)
    if c.meas:  # a measured torque is simultaneous with the state: it enters this update
        for i in range(n):
            st.tau[0, i] = tau_in[i]
    Mn, Cvn, gn, Sh, gh, Mh, Ah = estimation_step((p.pl, p.es, p.inv, p.rn, p.re), p.ob, k, 0,
                                                  st, (q, v, T), ws, e.rw)
    if k == 0:  # the observers' state starts here (their reset at the first sample)
        for i in range(n):
            st.n[0, i] = Sh[i] + gh[i]
            for j in range(n):
                st.A[0, i, j] = Ah[i, j]
    hat, nn = st.hat[:, 0], p.nn
    tau_nn = out[1]
    if nn.log:
        learned_signals(nn, k, (st.nn_v[0], st.nn_a[0]), (T.x, T.xdot, q, v),
                        (ws.xi, ws.xs, ws.h), (tau_nn, out[5], out[6], out[7:10]), True)
    else:
        for i in range(n):
            tau_nn[i] = 0.0
            out[5, i] = 0.0
    sep = c.sep
    for i in range(n):
        out[0, i] = hat[sep, i] if sep >= 0 else 0.0
        out[3, i] = v[i]
        st.tau[0, i] = tau_in[i]  # what the observers are given next period
    separate_into(out[0], tau_nn, out[2])  # τ̂_ext
    task_force_step(T.J, out[2], c.force[0], c.force[1], ws.t[T_F_LOG], ws.s3, ws.t[T_TMP],
                    ws.lu3)
    for j in range(3):
        out[4, j] = ws.t[T_F_LOG][j]


class Estimator:
    """External torque and force from joint angles and commanded torques, online.

    Build it with :meth:`from_config`; call :meth:`update` once per control period.

    Args:
        simulation: A built :class:`~phantom_ctrl.sim.engine.Simulation` whose robot,
            estimate model and observers the estimator uses (its first observer is
            separated), and whose ``residual_model`` is the learned model (or None).
        velocity_cutoff: Cutoff [Hz] of the filter on the differenced angles when
            :meth:`update` is not given velocities; None = unfiltered.
        singular_damping: λ_max [m/rad] of the force mapping's damping, reached at an exact
            singularity: the mapping is :func:`~phantom_ctrl.learning.force.task_force`'s
            (one compiled step, exact away from singularities, damped with a λ that grows as
            σ_min falls below ``force_threshold``).
        torque: What :meth:`update` is given: ``commanded`` (the torque sent now, acting over
            the next period: it enters the observer at the next call) or ``measured`` (joint
            torque sensors, simultaneous with q: it enters this call's update).
        add_gravity: The torque excludes gravity (Franka's commanded τ_d): ĝ(q) of the
            robot's URDF model is added to it.
        force_threshold: ε [m/rad], the σ_min of J below which the force mapping damps.

    Attributes:
        missed_periods: Control periods missed so far: stamps given to :meth:`update` more
            than 1.5 periods apart count the periods between them (the observer still
            advances one period per call).
        repeated_stamps: Calls whose stamp was not after the previous call's.

    Raises:
        ConfigError: If a component has no compiled form, or the settings are invalid.
    """

    def __init__(self, simulation: Any, velocity_cutoff: float | None = 50.0,
                 singular_damping: float = DEFAULT_DAMPING, torque: str = "commanded",
                 add_gravity: bool = False, force_threshold: float = DEFAULT_THRESHOLD):
        from phantom_ctrl.sim.core import compiled, lowering

        sim = simulation
        if not sim.observers:
            raise ConfigError("observers: the estimator needs an observer")
        forms = lowering.robot_forms(sim, strict=True)
        reason = lowering.unsupported_reason(sim, forms, strict=True)
        if forms is None or reason is not None:
            raise ConfigError(f"the estimator cannot compile this model: {reason}")
        self.simulation, self.n, self.dt = sim, sim.plant.nv, float(sim.settings.dt)
        self.names = tuple(sim.observers)
        self._lowering, self._compiled, self._forms = lowering, compiled, forms
        self._sensors = sensor_arrays(SensorsCfg(velocity_cutoff=velocity_cutoff), self.n,
                                      self.dt, 0)._replace(difference=True)  # q̇ from q
        if not (singular_damping >= 0 and force_threshold >= 0):
            raise ConfigError("singular_damping and force_threshold must be ≥ 0 [m/rad]")
        if torque not in ("commanded", "measured"):
            raise ConfigError(f"torque must be 'commanded' or 'measured', got {torque!r}")
        self._measured, self._add_gravity = torque == "measured", bool(add_gravity)
        self.missed_periods, self.repeated_stamps = 0, 0
        self._t_prev: float | None = None
        self._force = (float(singular_damping), float(force_threshold))
        self._e: Any = None
        self._call: Any = _step  # the compiled step for checked arrays (set by reset)
        self._seen: tuple = ()  # update_into's last arrays of exactly the step's types
        self._inv: bool | None = None
        self._k = 0
        self._out = np.zeros((10, self.n))

    @classmethod
    def load(cls, folder: str | Path, singular_damping: float = DEFAULT_DAMPING) -> Estimator:
        """The estimator a ``python -m phantom_ctrl.learn`` folder describes.

        Reads ``estimator.yaml`` (robot, estimate, observers, period, torque convention), the
        identified model ``identified.yaml`` and the network's ``network.npz`` /
        ``network.yaml`` — data only (YAML and arrays, no pickle): loading a folder runs no
        code from it.

        Raises:
            ConfigError: If the folder or its description is missing or malformed.
            ModelError: On a malformed identified model or network.
        """
        from phantom_ctrl.sim.config import read_yaml

        folder = Path(folder)
        path = folder / "estimator.yaml"
        if not path.is_file():
            raise ConfigError(f"{folder}: not a learn folder (no estimator.yaml; written by "
                              "python -m phantom_ctrl.learn)")
        desc = read_yaml(path)
        if not isinstance(desc, dict) or desc.get("format") != "phantom_ctrl.estimator":
            raise ConfigError(f"{path}: not a phantom_ctrl.estimator description")
        if desc.get("version") != 1:
            raise ConfigError(f"{path}: unsupported version {desc.get('version')!r}")
        section = {k: desc[k] for k in ("robot", "estimate", "observers", "sim") if k in desc}
        estimate = dict(section.get("estimate") or {})
        if estimate.get("identified"):
            estimate["identified"] = str(folder / estimate["identified"])
        section["estimate"] = estimate
        model = None
        if desc.get("network"):
            from phantom_ctrl.learning.store import load_network

            model = load_network(folder, str(desc["network"]))
        return cls.from_config(section, model, desc.get("velocity_cutoff", 50.0),
                               singular_damping, str(desc.get("torque", "commanded")),
                               bool(desc.get("add_gravity", False)))

    @classmethod
    def from_config(cls, config: str | Path | dict, model: Any = None,
                    velocity_cutoff: float | None = 50.0,
                    singular_damping: float = DEFAULT_DAMPING, torque: str | None = None,
                    add_gravity: bool | None = None) -> Estimator:
        """An estimator from a config's robot, estimate, observers, sim (dt) sections.

        Args:
            config: A YAML path, the name of a shipped config (``learn_phantom``) or a
                mapping: a simulation config, an experiment config (its ``base``), or a
                learn config; sections other than :data:`ESTIMATOR_KEYS` are ignored.
            model: The learned model, a path to its ``model.joblib``, or a learn folder
                (its network, stored as data); None = the observer alone (τ̂_ext =
                τ̂_observer).
            velocity_cutoff: See the class.
            singular_damping: See the class.
            torque: See the class; None = a learn config's ``torque`` (else commanded).
            add_gravity: See the class; None = a learn config's ``add_gravity`` (else false).
        """
        from phantom_ctrl.resources import resolve_config
        from phantom_ctrl.sim.build import build, load_regressor
        from phantom_ctrl.sim.config import parse_config, read_yaml

        if isinstance(config, (str, Path)):
            raw = read_yaml(resolve_config(config))
        else:
            raw = dict(config)
        if not isinstance(raw, dict):
            raise ConfigError("config must be a mapping at the top level")
        if "experiment" in raw:
            raw = dict(raw.get("base") or {})
        section = {k: raw[k] for k in ESTIMATOR_KEYS if k in raw}
        if "dt" in raw and "sim" not in raw:
            section["sim"] = {"dt": raw["dt"]}
        torque = raw.get("torque", "commanded") if torque is None else torque
        add_gravity = bool(raw.get("add_gravity", False)) if add_gravity is None else add_gravity
        section["compensation"] = {"source": "none"}
        section["friction"] = {"enabled": False}  # the plant's; the estimator has none
        section.pop("sensors", None)  # the estimator's own velocity filter replaces them
        if isinstance(model, (str, Path)):
            model = load_regressor(model)
        built = build(parse_config(section), residual_model=model)
        return cls(built.simulation, velocity_cutoff, singular_damping, str(torque), add_gravity)

    def reset(self, q0: np.ndarray, v0: np.ndarray | None = None) -> None:
        """Start at the angles q0 [rad] (and velocities v0 [rad/s], default zero)."""
        q = self._vector(q0, "q0")[None]
        v = np.zeros_like(q) if v0 is None else self._vector(v0, "v0")[None]
        lw, cp, sim, forms = self._lowering, self._compiled, self.simulation, self._forms
        # (inv: an argument of the step)
        est, self._inv, n0, M0 = cp.estimate_arrays(sim, forms, q, v)
        ob, _ = lw.lower_observers(sim, M0, est.const)
        # the acceleration check at the estimator's own rate (the loop's runs at its log rows)
        nn = lw.lower_network(sim)._replace(acc_dt=self.dt, acc_alpha=acceleration_alpha(self.dt))
        state = lw.initial_state(q, v, n0, M0, q, ob, len(sim.observers), self._sensors)
        plant = cp.plant_arrays(sim, forms)
        rw_fields = [forms.plant, forms.nominal, forms.estimate or forms.nominal]
        from phantom_ctrl.model.rbd_kernels import workspace
        from phantom_ctrl.sim.core.kernel import RobotWork

        rw = RobotWork(*(workspace(r.rb) for r in rw_fields))
        T = terms_arrays(self.n)
        u = cp.uniform
        nn = u(nn)
        parts = Parts(u(plant), u(forms.plant), u(forms.nominal), u(rw_fields[2]), u(est),
                      self._inv, u(ob), nn, u(self._sensors))
        settings = Settings(self.dt, self._force, 0, self._measured, self._add_gravity)
        fields = (parts, u(state), loop_workspace(nn, self.n), rw, T, settings)
        with compile_level():  # compiles the bundle and the step (k = -1: nothing runs)
            self._e = _bundle(*fields)
            _step(self._e, -1, q[0], v[0], True, q[0], self._out)
        self._call = compiled_entry(_step, (self._e, 0, q[0], v[0], True, q[0],
                                            self._out))
        self._k = 0
        self._t_prev = None
        self._seen = ()

    def _vector(self, a: Any, name: str) -> np.ndarray:
        # always the estimator's own copy: a read-only array (a log's column, a message
        # buffer) is another type for Numba, and the step would be compiled again for it
        x = np.array(a, dtype=float)
        if x.shape != (self.n,):
            raise ShapeError(f"{name}: expected {self.n} joint values, got shape {x.shape}")
        if not np.isfinite(x).all():
            raise ShapeError(f"{name}: contains NaN or inf")
        return x

    def update(self, t: float, q: np.ndarray, tau_cmd: np.ndarray,
               v: np.ndarray | None = None) -> Estimate:
        """The estimate at time t [s] from the angles q [rad] and the torque commanded now.

        The torque [N·m] enters the observer at the next call; the velocity [rad/s] is
        optional (else estimated from the angles).

        The first call starts the estimator at q (as :meth:`reset`), unless it was reset.
        Stamps more than 1.5 periods apart are counted in :attr:`missed_periods` (the
        observer advances one period per call: resample a log with dropouts first), stamps
        not after the previous one in :attr:`repeated_stamps`; :attr:`Estimate.missed` says
        how many periods were missed just before this call.
        """
        t = float(t)
        missed = 0
        if self._t_prev is not None:
            gap = (t - self._t_prev) / self.dt
            if gap <= 0.0:
                self.repeated_stamps += 1
            elif gap > 1.5:
                missed = int(round(gap)) - 1
                self.missed_periods += missed
        self._t_prev = t
        args: list[Any] = []  # contiguous float64 arrays of n values, as the step takes them
        for name, a in (("q", q), ("tau_cmd", tau_cmd), ("v", v)):
            x = None if a is None else np.ascontiguousarray(a, dtype=float)
            if (x is None and name != "v") or (x is not None and x.shape != (self.n,)):
                raise ShapeError(f"{name}: expected {self.n} joint values, got shape "
                                 f"{None if a is None else np.shape(a)}")
            args.append(x)
        q, tau, v = args
        if self._e is None:
            self.reset(q, v)
        have_v = v is not None  # (the checked arrays: the compiled step is called directly)
        self._call(self._e, self._k, q, v if have_v else q, have_v, tau, self._out)
        self._k += 1
        own = self._out.copy()  # one copy of the buffer: the fields are its rows (views of it)
        flags = own[7:10].astype(bool)  # (0/1)
        e = _new_estimate(Estimate)  # the fields set directly (a frozen __init__ is slow)
        e.__dict__.update(t=t, tau_observer=own[0], tau_nn=own[1], tau_ext=own[2],
                          F_ext=own[4, :3], v=own[3], tau_nn_std=own[5],
                          out_of_domain=flags[2], qdd=own[6], out_of_domain_std=flags[0],
                          out_of_domain_acc=flags[1], missed=missed)
        return e

    def update_into(self, q: np.ndarray, tau_cmd: np.ndarray,
                    v: np.ndarray | None = None) -> np.ndarray:
        """:meth:`update` without the checks and the result object, for tight loops.

        Returns the estimator's own (10, n) buffer, overwritten by the next call: rows
        τ̂_observer, NN, τ̂_ext [N·m], v [rad/s], F̂_ext [N] in row 4's first 3 entries,
        the network's predictive std [N·m] (zeros for a model without one), the domain
        check's q̈ [rad/s²] and its flags std / acceleration / either (0/1).
        Arguments are float64 arrays of n values. Contiguous ones (read-only or not) go to
        the compiled step directly, checked once while the same arrays come again (a loop's
        own buffers, the fastest call); any other kind goes through Numba's dispatcher, which
        compiles the step once more for that type.
        """
        if self._e is None:
            self.reset(q, v)
        have_v = v is not None
        if not have_v:
            v = q
        seen, step = self._seen, self._call
        # the arrays of the last call (a loop's own buffers) are checked once
        if not (seen and q is seen[0] and tau_cmd is seen[1] and v is seen[2]):
            n = self.n
            if _exact(q, n) and _exact(tau_cmd, n) and _exact(v, n):
                self._seen = (q, tau_cmd, v)
            else:
                step = _step  # another kind of array: Numba's dispatcher checks its type
        step(self._e, self._k, q, v, have_v, tau_cmd, self._out)
        self._k += 1
        return self._out
