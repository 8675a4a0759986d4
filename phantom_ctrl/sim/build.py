"""From a validated :class:`SimConfig` to a ready :class:`Simulation` and its initial state."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from phantom_ctrl.components import CONTROLLERS
from phantom_ctrl.controllers.compensation import (
    LearnedCompensation,
    NoCompensation,
    ObserverCompensation,
)
from phantom_ctrl.controllers.scaled_gains import StartInertia
from phantom_ctrl.errors import ConfigError, GainError, ModelError, ShapeError
from phantom_ctrl.model.estimate import EstimateModel
from phantom_ctrl.model.home import home_posture
from phantom_ctrl.model.robot import RobotModel
from phantom_ctrl.observers.bandwidth import observer_params
from phantom_ctrl.observers.base import make_observer
from phantom_ctrl.sim import config as C
from phantom_ctrl.sim.build_sources import build_disturbances, build_friction, build_trajectory
from phantom_ctrl.sim.checks import Finding, PreflightReport, check_start, run_checks
from phantom_ctrl.sim.engine import Simulation

__all__ = ["Built", "build", "load_robot_cfg", "load_regressor", "build_estimate",
           "build_observers", "start_inertia", "start_posture"]


@dataclass(frozen=True)
class Built:
    """A simulation with its initial state (B, n) and what the checks before it saw.

    Attributes:
        simulation: The simulation.
        q0: Initial joint positions (B, n) [rad].
        v0: Initial joint velocities (B, n) [rad/s].
        checks: The findings of the checks before the first period
            (:mod:`phantom_ctrl.sim.checks`); their warnings are :attr:`warnings`.
    """

    simulation: Simulation
    q0: np.ndarray
    v0: np.ndarray
    checks: PreflightReport = field(default_factory=PreflightReport)

    @property
    def warnings(self) -> list[str]:
        """The checks' warning lines (the start posture, the reference)."""
        return self.checks.warnings


def load_robot_cfg(cfg: C.RobotCfg) -> RobotModel:
    """Load the robot a config names, on the backend it asks for.

    The model's load warnings (an inconsistent CAD inertia) are issued as
    :class:`~phantom_ctrl.errors.ModelWarning` s and kept in its ``load_warnings``.
    """
    from phantom_ctrl.model.compiled_robot import CompiledRobotModel
    from phantom_ctrl.model.loading import load_configured, load_phantom

    preset = cfg.urdf is None and cfg.name == "phantom"
    if cfg.backend == "analytic" and not preset:
        raise ConfigError("robot.backend: 'analytic' exists only for the phantom preset")
    if preset and (cfg.ee_frame is not None or cfg.task_frame is not None):
        raise ConfigError("robot.ee_frame/task_frame cannot be changed for the phantom preset")
    if preset and cfg.selects():
        raise ConfigError("robot.joints/locked/base cannot be changed for the phantom preset "
                          "(its three actuated coordinates are declared in its URDF)")
    if preset and cfg.backend in ("auto", "analytic"):
        return load_phantom("analytic")
    robot = load_phantom("pinocchio") if preset else load_configured(cfg)
    if cfg.backend == "pinocchio":
        return robot
    try:
        return CompiledRobotModel(robot)
    except ModelError:
        if cfg.backend == "compiled":
            raise
        return robot  # auto: a tree the compiled terms do not model stays on Pinocchio


def load_regressor(path: str | Path) -> Any:
    """Load a fitted regressor: a learn folder's network (stored as data), or a joblib file."""
    import joblib

    path = Path(path)
    if path.is_dir():
        from phantom_ctrl.learning.store import load_network

        if not (path / "network.npz").is_file():
            raise ConfigError(f"learned model folder {path} has no network.npz (a learn "
                              "folder written by python -m phantom_ctrl.learn)")
        return load_network(path, "network")
    if not path.is_file():
        raise ConfigError(f"learned model file not found: {path}")
    try:
        return joblib.load(path)
    except Exception as exc:  # noqa: BLE001 - any unpickling failure is a bad file
        raise ConfigError(f"cannot load learned model {path}: {exc}") from None


def build_estimate(cfg: C.EstimateCfg, robot: RobotModel) -> EstimateModel:
    """The estimate model an ``estimate:`` section describes, for ``robot``."""
    if cfg.identified is not None:
        from phantom_ctrl.model.estimate import JointFriction
        from phantom_ctrl.model.identified import load_identified, read_identified

        path, folder = Path(cfg.identified), Path(cfg.identified).is_dir()
        if folder:
            path = path / "identified.yaml"
            if not path.is_file():
                raise ConfigError(f"estimate.identified: learn folder {cfg.identified} has no "
                                  "identified.yaml (its config did not identify)")
        friction = None
        if cfg.friction or (cfg.friction is None and folder):
            section = read_identified(path).friction
            friction = JointFriction.from_section(section, robot.nv, str(path))
        return EstimateModel.from_robot(load_identified(path, robot), cfg.mass_matrix, friction)
    if cfg.friction:
        raise ConfigError("estimate.friction: only an identified model carries friction "
                          "(set estimate.identified)")
    if cfg.perturbation is not None:
        p = cfg.perturbation
        return EstimateModel.perturbed(robot, p.spread, p.seed, cfg.mass_matrix)
    return EstimateModel.scaled(robot.nv, cfg.model_error, cfg.mass_matrix)


def _controller(cfg: Any, q_home: np.ndarray, start: StartInertia) -> Any:
    """The controller a ``controller:`` section names (its registered factory)."""
    return CONTROLLERS.build(cfg, q_home, start=start)


def start_inertia(robot: RobotModel, estimate: EstimateModel, q0: np.ndarray) -> StartInertia:
    """The robot and its estimate at the start posture q0 (n,), for the derived gains."""
    M = np.array(robot.mass_matrix(q0), dtype=float)
    return StartInertia(M, np.array(estimate.inertia(q0, M), dtype=float),
                        np.asarray(robot.jacobian(q0)))


def _compensation_for(cfg: C.CompensationCfg, observers: dict[str, Any],
                      residual_model: Any) -> Any:
    """The section's compensation; ``learned`` without a file uses ``residual_model``."""
    if cfg.source == "learned" and cfg.model is None and residual_model is not None:
        return LearnedCompensation(residual_model)
    return _compensation(cfg, observers)


def _compensation(cfg: C.CompensationCfg, observers: dict[str, Any]) -> Any:
    if cfg.source == "none":
        return NoCompensation()
    if cfg.source == "observer":
        if cfg.observer not in observers:
            raise ConfigError(
                f"compensation.observer: {cfg.observer!r} is not in observers "
                f"({', '.join(observers) or 'none'})"
            )
        return ObserverCompensation(cfg.observer)
    if cfg.model is None:
        raise ConfigError("compensation.model: a learned compensation needs a model file")
    return LearnedCompensation(load_regressor(cfg.model))


def build_observers(
    cfgs: Sequence[C.ObserverCfg], n: int, M0: np.ndarray | None = None
) -> dict[str, Any]:
    """The observers of an ``observers:`` section by name, for n joints (fresh objects).

    Args:
        cfgs: The observer sections.
        n: Number of joints.
        M0: The estimate's M̂ at the start posture (n, n) [kg·m²]: with it a ``bandwidth``
            param becomes gains and an NDOB without Y gets Y = 95.8 rad/s · M̂(q0)
            (:mod:`phantom_ctrl.observers.bandwidth`); None keeps the classes' defaults.
    """
    out = {}
    for i, o in enumerate(cfgs):
        try:
            out[o.name] = make_observer(o.name, n, **observer_params(o.name, o.params, n, M0))
        except (ConfigError, GainError, ShapeError) as exc:
            raise type(exc)(f"observers[{i}]: {exc}") from None
        except (TypeError, ValueError) as exc:  # free-form params: a wrong name or type
            raise ConfigError(f"observers[{i}].params: {exc}") from None
    return out


def _start(cfg: C.SimConfig, robot: RobotModel) -> np.ndarray:
    """``robot.q0``, or the robot's default home posture (:func:`home_posture`)."""
    return start_posture(cfg.robot, robot)


def start_posture(section: Any, robot: RobotModel) -> np.ndarray:
    """The start posture [rad] of a ``robot:`` section: its ``q0``, or the robot's home posture.

    The posture the derived gains are computed at (:func:`start_inertia`).

    Raises:
        ConfigError: If ``q0`` has the wrong length or is outside the joint limits.
    """
    if section.q0 is None:
        return home_posture(robot)
    q0 = np.asarray(section.q0, dtype=float)
    if q0.shape != (robot.nv,):
        raise ConfigError(f"robot.q0: expected {robot.nv} joint values, got {q0.size}")
    lo, hi = np.asarray(robot.q_lower), np.asarray(robot.q_upper)
    for i in np.flatnonzero((lo < hi) & ((q0 < lo) | (q0 > hi))):
        raise ConfigError(f"robot.q0: joint {i + 1} = {q0[i]:.4g} rad is outside its limits "
                          f"[{lo[i]:.4g}, {hi[i]:.4g}] rad")
    return q0


def _log_columns(sim: Simulation) -> int:
    """Float64 columns of one run's log: joint and task signals, estimates, measured state.

    See docs/design.md §5 (outputs) and §8 (what a run with sensors adds).
    """
    n = sim.plant.nv
    sensed = (2 * n + 2 * 3) if sim.sensors is not None else 0
    return 1 + 6 * n + 5 * 3 + (len(sim.observers) + 2) * n + sensed


def build(
    cfg: C.SimConfig,
    robot: RobotModel | None = None,
    residual_model: Any = None,
    metadata: dict[str, Any] | None = None,
) -> Built:
    """Assemble the simulation a config describes.

    Args:
        cfg: Validated config.
        robot: Already-loaded robot (saves reloading in experiments); default from the config.
        residual_model: A fitted τ_int regressor to log ``tau_nn``/``tau_ext_hat`` (overrides
            ``cfg.residual_model``) and, with ``compensation.source: learned`` and no model
            file, to compensate with.
        metadata: Extra metadata for the log.
    """
    robot = load_robot_cfg(cfg.robot) if robot is None else robot
    settings = cfg.sim  # the engines' settings are the config's ``sim:`` section
    q_start = _start(cfg, robot)
    estimate = build_estimate(cfg.estimate, robot)
    start = start_inertia(robot, estimate, q_start)
    observers = build_observers(cfg.observer_list(), robot.nv, start.M_hat)
    if len(observers) != len(cfg.observer_list()):
        raise ConfigError("observers: each observer may appear only once")
    if residual_model is None and cfg.residual_model is not None:
        residual_model = load_regressor(cfg.residual_model)
    compensation = _compensation_for(cfg.compensation, observers, residual_model)
    traj, q0, v0 = build_trajectory(cfg, robot, q_start)
    q0_given = cfg.robot.q0 is not None
    posture = check_start(robot, cfg.controller, q0, q0_given)  # before gains derived there
    disturbances, rigid_mass = build_disturbances(cfg, robot, traj)
    plant, nominal = robot, None
    if rigid_mass > 0:
        plant, nominal = robot.with_point_mass(rigid_mass), robot
    controller = _controller(cfg.controller, q_start, start)
    sim = Simulation(
        plant=plant,
        estimate=estimate,
        controller=controller,
        trajectory=traj,
        observers=observers,
        compensation=compensation,
        disturbances=disturbances,
        friction=build_friction(cfg.friction, robot),
        residual_model=residual_model,
        nominal=nominal,
        settings=settings,
        sensors=cfg.sensors,
        metadata=_with_derived(dict(metadata or {}), cfg, controller, observers),
    )
    settings.check_log_memory(q0.shape[0], _log_columns(sim))
    loaded = tuple(Finding("robot model", "warning", math.inf, w) for w in robot.load_warnings)
    report = run_checks(sim, q0, v0, q0_given, start=posture)
    sim.preflight = PreflightReport(loaded + report.findings)
    return Built(sim, q0, v0, sim.preflight)


def _with_derived(meta: dict[str, Any], cfg: C.SimConfig, controller: Any,
                  observers: dict[str, Any]) -> dict[str, Any]:
    """The metadata with the gains derived from the robot (``derived``), if any."""
    derived: dict[str, Any] = {}
    if getattr(cfg.controller, "stiffness", 0.0) is None:
        derived.update({"controller.stiffness": controller.K.tolist(),
                        "controller.damping": controller.D.tolist()})
    ns = getattr(controller, "null_space", None)
    ns_cfg = getattr(cfg.controller, "null_space", None)
    if ns is not None and ns_cfg is not None and None in (ns_cfg.stiffness, ns_cfg.damping):
        derived.update({"controller.null_space.stiffness": ns.K.tolist(),
                        "controller.null_space.damping": ns.D.tolist(),
                        "controller.null_space.singular_damping": ns.singular_damping})
    for o in cfg.observer_list():
        if "bandwidth" in o.params or (o.name == "ndob" and "Y" not in o.params):
            derived[f"observers.{o.name}"] = {
                k: np.asarray(v).tolist() for k, v in vars(observers[o.name]).items()
                if k in ("Y", "K_O", "omega", "K1", "K2")}
    return dict(meta, derived=derived) if derived else meta
