"""Validated experiment configuration (pydantic), loaded from YAML.

Unknown keys, wrong types and out-of-range values are :class:`ConfigError` s that name the key.
The ``trajectory`` and ``disturbances`` sections are the config models their modules register
(:mod:`phantom_ctrl.components`); importing the two packages registers them.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import BaseModel, Field, ValidationError

import phantom_ctrl.disturbances  # noqa: F401 - registers the disturbance sections
import phantom_ctrl.trajectories  # noqa: F401 - registers the trajectory sections
from phantom_ctrl.components import DISTURBANCES, TRAJECTORIES, Gain, Strict
from phantom_ctrl.errors import ConfigError
from phantom_ctrl.trajectories.figure_eight import FigureEightCfg

__all__ = ["SimConfig", "load_config", "parse_config", "apply_overrides"]

_Strict = Strict  # the base of every section


class RobotCfg(_Strict):
    """Which robot: ``phantom``, an example-robot-data name, or ``urdf: path``.

    ``backend``: ``pinocchio`` evaluates every term with Pinocchio; ``compiled`` with the
    compiled rigid-body algorithms (any tree of revolute/prismatic joints), ``analytic``
    (phantom only) with the closed-form Cavusoglu model; both are checked against Pinocchio at
    load and are what the compiled loop (``sim.engine``) runs on. ``auto`` (default) is
    ``analytic`` for the phantom preset and ``compiled`` otherwise.
    """

    name: str = "phantom"
    backend: Literal["auto", "pinocchio", "analytic", "compiled"] = "auto"
    urdf: str | None = None
    ee_frame: str | None = None
    task_frame: str | None = None
    q0: list[float] | None = None


class SimCfg(_Strict):
    """Timing: duration [s], control period dt [s], substeps, integrator, logging, seed, engine."""

    duration: float = Field(20.0, gt=0)
    dt: float = Field(1e-3, gt=0, le=0.1)
    substeps: int = Field(1, ge=1, le=1000)
    integrator: Literal["semi_implicit_euler", "rk4"] = "semi_implicit_euler"
    log_every: int = Field(10, ge=1)
    seed: int = Field(0, ge=0)
    saturate: bool = False
    engine: Literal["auto", "compiled", "numpy"] = "auto"
    threads: int = Field(1, ge=0)  # compiled loop: threads over the runs (0: one per core)


class PerturbationCfg(_Strict):
    """Per-body mass/inertia factors drawn from U(1 − spread, 1 + spread)."""

    spread: float = Field(0.1, ge=0, lt=1)
    seed: int = Field(0, ge=0)


class EstimateCfg(_Strict):
    """The controller's model: paper error level e, constant M̂ diagonal [kg·m²], or others."""

    model_error: float = Field(0.1, ge=0, le=1)
    mass_matrix: float | None = Field(1e-3, gt=0)
    perturbation: PerturbationCfg | None = None
    identified: str | None = None


class FrictionCfg(_Strict):
    """Stribeck friction (Eq. 5) of the true plant; None values take the Phantom's Table I."""

    enabled: bool = True
    Fc: list[float] | None = None
    Fs: list[float] | None = None
    Fv: list[float] | None = None
    vs: list[float] | None = None
    smooth_velocity: float | None = Field(None, gt=0)


class NullSpaceCfg(_Strict):
    """Null-space posture term of a redundant arm (impedance only, see NullSpacePosture).

    D_null [N·m·s/rad] and K_null [N·m/rad] per joint (or scalar); the posture target is the
    run's start pose (``robot.q0`` or the robot's home posture); projector ``dynamic``
    (dynamically consistent, J M̂⁻¹ τ_null = 0) or ``simple`` (J τ_null = 0).
    """

    damping: Gain = 0.0
    stiffness: Gain = 0.0
    projector: Literal["dynamic", "simple"] = "dynamic"


class ControllerCfg(_Strict):
    """Impedance (Eq. 3) or PD with gravity compensation (Eq. 4); K_m [N/m], D_m [N·s/m].

    ``singular_damping`` λ [m] of the damped least-squares J⁻¹ (None: exact for a square J,
    1e-2 m otherwise); ``null_space``: posture damping/stiffness for 6/7-DOF arms.
    """

    type: Literal["impedance", "pd_gravity"] = "impedance"
    stiffness: Gain = 7.5
    damping: Gain | None = None
    singular_damping: float | None = Field(None, ge=0)
    null_space: NullSpaceCfg | None = None


class ObserverCfg(_Strict):
    """An observer by registry name with its gains."""

    name: str
    params: dict[str, Any] = Field(default_factory=dict)


class CompensationCfg(_Strict):
    """What the controller subtracts: none, an observer's lumped estimate, or a learned model."""

    source: Literal["none", "observer", "learned"] = "observer"
    observer: str = "ndob"
    model: str | None = None


TrajectoryCfg = TRAJECTORIES.config_union()


DisturbanceCfg = DISTURBANCES.config_union()


class SimConfig(_Strict):
    """One simulation (one run or a batch) as DESIGN §5 describes it."""

    robot: RobotCfg = Field(default_factory=RobotCfg)
    sim: SimCfg = Field(default_factory=SimCfg)
    estimate: EstimateCfg = Field(default_factory=EstimateCfg)
    friction: FrictionCfg = Field(default_factory=FrictionCfg)
    controller: ControllerCfg = Field(default_factory=ControllerCfg)
    observers: list[ObserverCfg | str] = Field(default_factory=lambda: ["ndob"])  # type: ignore[arg-type]
    compensation: CompensationCfg = Field(default_factory=CompensationCfg)
    trajectory: TrajectoryCfg = Field(default_factory=lambda: FigureEightCfg(type="figure_eight"))
    disturbances: list[DisturbanceCfg] = Field(default_factory=list)
    residual_model: str | None = None

    def observer_list(self) -> list[ObserverCfg]:
        """The observers, names promoted to ObserverCfg."""
        return [ObserverCfg(name=o) if isinstance(o, str) else o for o in self.observers]


def _format(exc: ValidationError) -> str:
    err = exc.errors()[0]
    loc = ".".join(str(p) for p in err["loc"])
    msg = err["msg"]
    if err["type"] == "extra_forbidden":
        msg = "unknown key"
    more = f" (and {len(exc.errors()) - 1} more)" if len(exc.errors()) > 1 else ""
    return f"{loc}: {msg}{more}"


def parse_config(raw: Any, model: type[BaseModel] = SimConfig) -> Any:
    """Validate a raw mapping against ``model``; raise ConfigError naming the key."""
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise ConfigError(f"config must be a mapping at the top level, got {type(raw).__name__}")
    try:
        return model.model_validate(raw)
    except ValidationError as exc:
        raise ConfigError(f"invalid config: {_format(exc)}") from None


def read_yaml(path: str | Path) -> Any:
    """Read a YAML file; ConfigError on a missing file or malformed YAML."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"config file not found: {path}")
    try:
        return yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        raise ConfigError(f"malformed YAML in {path}{where}") from None


def apply_overrides(raw: Any, overrides: list[str]) -> Any:
    """Apply ``key.path=value`` overrides (values parsed as YAML) to a raw config mapping."""
    raw = {} if raw is None else raw
    for item in overrides:
        key, sep, text = item.partition("=")
        if not sep or not key:
            raise ConfigError(f"--set expects key=value, got {item!r}")
        try:
            value = yaml.safe_load(text)
        except yaml.YAMLError:
            raise ConfigError(f"--set {key}: value {text!r} is not valid YAML") from None
        node = raw
        parts = key.split(".")
        for p in parts[:-1]:
            if not isinstance(node, dict):
                raise ConfigError(f"--set {key}: {p!r} is not a section")
            node = node.setdefault(p, {})
        if not isinstance(node, dict):
            raise ConfigError(f"--set {key}: parent is not a section")
        node[parts[-1]] = value
    return raw


def load_config(path: str | Path, overrides: list[str] | None = None) -> SimConfig:
    """Load and validate a simulation config from a YAML file."""
    return parse_config(apply_overrides(read_yaml(path), overrides or []))
