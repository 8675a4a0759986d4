"""From a validated :class:`SimConfig` to a ready :class:`Simulation` and its initial state."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from phantom_ctrl.components import CONTROLLERS
from phantom_ctrl.controllers.compensation import (
    LearnedCompensation,
    NoCompensation,
    ObserverCompensation,
)
from phantom_ctrl.errors import ConfigError, FrameNotFound, GainError, ModelError, ShapeError
from phantom_ctrl.model.estimate import EstimateModel
from phantom_ctrl.model.home import home_posture
from phantom_ctrl.model.robot import RobotModel
from phantom_ctrl.observers.base import make_observer
from phantom_ctrl.sim import config as C
from phantom_ctrl.sim.build_sources import build_disturbances, build_friction, build_trajectory
from phantom_ctrl.sim.engine import Simulation

__all__ = ["Built", "build", "load_robot_cfg", "load_regressor", "build_estimate",
           "build_observers"]


@dataclass(frozen=True)
class Built:
    """A simulation with its initial state (B, n)."""

    simulation: Simulation
    q0: np.ndarray
    v0: np.ndarray


def load_robot_cfg(cfg: C.RobotCfg) -> RobotModel:
    """Load the robot a config names, on the backend it asks for."""
    from phantom_ctrl.model.compiled_robot import CompiledRobotModel
    from phantom_ctrl.model.loading import load_phantom, load_robot

    preset = cfg.urdf is None and cfg.name == "phantom"
    if cfg.backend == "analytic" and not preset:
        raise ConfigError("robot.backend: 'analytic' exists only for the phantom preset")
    if preset and (cfg.ee_frame is not None or cfg.task_frame is not None):
        raise ConfigError("robot.ee_frame/task_frame cannot be changed for the phantom preset")
    if preset and cfg.backend in ("auto", "analytic"):
        return load_phantom("analytic")
    if preset:
        robot = load_phantom("pinocchio")
    elif cfg.urdf is not None:
        try:
            robot = load_robot(cfg.urdf, ee_frame=cfg.ee_frame, task_frame=cfg.task_frame)
        except FrameNotFound:
            raise
        except ModelError as exc:
            raise ModelError(f"robot.urdf: {exc}") from None
    else:
        robot = load_robot(cfg.name, ee_frame=cfg.ee_frame, task_frame=cfg.task_frame)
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


def _controller(cfg: Any, q_home: np.ndarray) -> Any:
    """The controller a ``controller:`` section names (its registered factory)."""
    return CONTROLLERS.build(cfg, q_home)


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


def build_observers(cfgs: Sequence[C.ObserverCfg], n: int) -> dict[str, Any]:
    """The observers of an ``observers:`` section by name, for n joints (fresh objects)."""
    out = {}
    for i, o in enumerate(cfgs):
        try:
            out[o.name] = make_observer(o.name, n, **o.params)
        except (ConfigError, GainError, ShapeError) as exc:
            raise type(exc)(f"observers[{i}]: {exc}") from None
        except (TypeError, ValueError) as exc:  # free-form params: a wrong name or type
            raise ConfigError(f"observers[{i}].params: {exc}") from None
    return out


def _start(cfg: C.SimConfig, robot: RobotModel) -> np.ndarray:
    """``robot.q0``, or the robot's default home posture (:func:`home_posture`)."""
    if cfg.robot.q0 is None:
        return home_posture(robot)
    q0 = np.asarray(cfg.robot.q0, dtype=float)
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
    observers = build_observers(cfg.observer_list(), robot.nv)
    if len(observers) != len(cfg.observer_list()):
        raise ConfigError("observers: each observer may appear only once")
    if residual_model is None and cfg.residual_model is not None:
        residual_model = load_regressor(cfg.residual_model)
    comp_cfg = cfg.compensation
    if comp_cfg.source == "learned" and comp_cfg.model is None and residual_model is not None:
        compensation: Any = LearnedCompensation(residual_model)
    else:
        compensation = _compensation(comp_cfg, observers)
    q_start = _start(cfg, robot)
    traj, q0, v0 = build_trajectory(cfg, robot, q_start)
    disturbances, rigid_mass = build_disturbances(cfg, robot, traj)
    plant, nominal = robot, None
    if rigid_mass > 0:
        plant, nominal = robot.with_point_mass(rigid_mass), robot
    sim = Simulation(
        plant=plant,
        estimate=build_estimate(cfg.estimate, robot),
        controller=_controller(cfg.controller, q_start),
        trajectory=traj,
        observers=observers,
        compensation=compensation,
        disturbances=disturbances,
        friction=build_friction(cfg.friction, robot),
        residual_model=residual_model,
        nominal=nominal,
        settings=settings,
        sensors=cfg.sensors,
        metadata=dict(metadata or {}),
    )
    settings.check_log_memory(q0.shape[0], _log_columns(sim))
    _check_discretisations(sim, q0, v0)
    return Built(sim, q0, v0)


def _check_discretisations(sim: Simulation, q0: np.ndarray, v0: np.ndarray) -> None:
    """Every observer's discretisation at dt and the initial M̂, before any period runs.

    The checks the compiled loop's lowering makes (e.g. the explicit NDOB's stability), for
    either engine: a gain unstable at the control period is a build-time GainError.
    """
    compiled = [(name, o) for name, o in sim.observers.items()
                if hasattr(o, "compiled_parameters")]
    if not compiled:
        return
    true = sim.plant.terms(q0, v0)
    nominal = true if sim.nominal is None else sim.nominal.terms(q0, v0)
    M0 = np.array(np.broadcast_to(sim.estimate.terms(q0, v0, nominal).M,
                                  (q0.shape[0], sim.plant.nv, sim.plant.nv)))
    A0 = np.linalg.inv(M0)
    for name, o in compiled:
        try:
            o.compiled_parameters(A0, M0, sim.estimate.M_hat is not None, sim.settings.dt)
        except GainError as exc:
            raise GainError(f"observers: {name}: {exc}") from None
