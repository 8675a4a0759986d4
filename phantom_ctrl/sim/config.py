"""Validated experiment configuration (pydantic), loaded from YAML.

Unknown keys, wrong types and out-of-range values are :class:`ConfigError` s that name the key.
The ``trajectory`` and ``disturbances`` sections are the config models their modules register
(:mod:`phantom_ctrl.components`); importing the two packages registers them.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, Field, ValidationError, model_validator

import phantom_ctrl.controllers  # noqa: F401 - registers the controller sections
import phantom_ctrl.disturbances  # noqa: F401 - registers the disturbance sections
import phantom_ctrl.trajectories  # noqa: F401 - registers the trajectory sections
from phantom_ctrl.components import CONTROLLERS, DISTURBANCES, SENSORS, TRAJECTORIES, Strict
from phantom_ctrl.controllers.compensation import CompensationCfg
from phantom_ctrl.controllers.impedance import ImpedanceCfg
from phantom_ctrl.controllers.null_space import NullSpaceCfg
from phantom_ctrl.errors import ConfigError
from phantom_ctrl.model.estimate import EstimateCfg, PerturbationCfg
from phantom_ctrl.model.friction import FrictionCfg
from phantom_ctrl.model.loading import RobotCfg
from phantom_ctrl.observers.base import ObserverCfg
from phantom_ctrl.sensors import SensorsCfg
from phantom_ctrl.sim.robot_defaults import apply_robot_defaults
from phantom_ctrl.sim.settings import SimSettings
from phantom_ctrl.trajectories.figure_eight import FigureEightCfg

__all__ = ["SimConfig", "load_config", "parse_config", "apply_overrides", "RobotCfg", "SimCfg",
           "EstimateCfg", "PerturbationCfg", "FrictionCfg", "NullSpaceCfg", "ControllerCfg",
           "ObserverCfg", "CompensationCfg", "SensorsCfg"]

_Strict = Strict  # the base of every section


#: The ``sim:`` section is the engines' own settings type; ``SimCfg`` is its config-side name.
SimCfg = SimSettings


TrajectoryCfg = TRAJECTORIES.config_union()


DisturbanceCfg = DISTURBANCES.config_union()


#: The ``controller:`` section, by ``type`` (none given: the impedance controller).
ControllerCfg = CONTROLLERS.config_union(default="impedance")
#: The ``sensors:`` section: a registered sensor model (a section without ``type``: encoders).
SensorsConfig = SENSORS.config_union(default="encoders")


class SimConfig(_Strict):
    """One simulation (one run or a batch) as docs/design.md §5 describes it.

    Defaults are Table I's on the PHANToM and scale to any other robot
    (:mod:`phantom_ctrl.sim.robot_defaults`).
    """

    robot: RobotCfg = Field(default_factory=RobotCfg)
    sim: SimCfg = Field(default_factory=SimCfg)
    estimate: EstimateCfg = Field(default_factory=EstimateCfg)
    friction: FrictionCfg = Field(default_factory=FrictionCfg)
    controller: ControllerCfg = Field(default_factory=ImpedanceCfg)  # type: ignore[valid-type]
    observers: list[ObserverCfg | str] = Field(default_factory=lambda: ["ndob"])  # type: ignore[arg-type]
    compensation: CompensationCfg = Field(default_factory=CompensationCfg)
    trajectory: TrajectoryCfg = Field(  # type: ignore[valid-type]  # a registry-built union
        default_factory=lambda: FigureEightCfg(type="figure_eight")
    )
    disturbances: list[DisturbanceCfg] = Field(default_factory=list)  # type: ignore[valid-type]
    residual_model: str | None = None
    sensors: SensorsConfig | None = None  # type: ignore[valid-type]

    @model_validator(mode="before")
    @classmethod
    def _robot_defaults(cls, raw: Any) -> Any:
        return apply_robot_defaults(raw)

    def observer_list(self) -> list[ObserverCfg]:
        """The observers, names promoted to ObserverCfg."""
        return [ObserverCfg(name=o) if isinstance(o, str) else o for o in self.observers]


def _format(exc: ValidationError) -> str:
    err = exc.errors()[0]
    loc = ".".join(str(p) for p in err["loc"])
    msg = err["msg"].removeprefix("Value error, ")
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


class _UniqueKeyLoader(yaml.SafeLoader):
    """A SafeLoader on which a key repeated in one mapping is an error, not "the later wins"."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        seen: set[Any] = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)  # type: ignore[no-untyped-call]
            if key in seen:
                mark = key_node.start_mark
                raise ConfigError(f"duplicate key {key!r} (line {mark.line + 1}, column "
                                  f"{mark.column + 1})")
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


def read_yaml(path: str | Path) -> Any:
    """Read a YAML config file.

    The file must be UTF-8 text with no key repeated in a mapping, and must not be empty: an
    empty file (or one holding only comments) is refused rather than run with every default;
    a file holding ``{}`` asks for the defaults explicitly.

    Raises:
        ConfigError: A missing, unreadable, non-UTF-8, empty or malformed file, or a
            duplicate key, naming the file (and the line).
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"config file not found: {path}")
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"config {path} is not UTF-8 text (byte {exc.start})") from None
    except OSError as exc:
        raise ConfigError(f"cannot read config {path}: {exc.strerror}") from None
    try:
        data = yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 - a SafeLoader
    except ConfigError as exc:
        raise ConfigError(f"{exc} in {path}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        raise ConfigError(f"malformed YAML in {path}{where}") from None
    if data is None:
        raise ConfigError(f"config {path} is empty; write '{{}}' to run every default")
    return data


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
    """Load and validate a simulation config.

    Args:
        path: A YAML file, or the name of a shipped config (``figure_eight_quick``) when no
            such file exists, as the command line's ``--config NAME``.
        overrides: ``key=value`` strings, as ``--set``.

    Raises:
        ConfigError: A missing file or unknown name (the shipped names are listed), or an
            invalid config, naming the key.
    """
    from phantom_ctrl.resources import resolve_config

    return parse_config(apply_overrides(read_yaml(resolve_config(path)), overrides or []))
