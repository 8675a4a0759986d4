"""Sweep configs: a base config plus a grid and/or list of overrides, expanded into runs.

A sweep config (YAML) has these keys::

    base: figure_eight_quick.yaml    # a sim or experiment config: path (relative to the
                                     # sweep file) or an inline mapping
    fixed: {sim.duration: 0.5}       # overrides applied to every run (optional)
    grid:                            # cartesian product, first key varies slowest (optional)
      estimate.model_error: [0.0, 0.1]
      sim.seed: [0, 1, 2]
    list:                            # explicit variants (optional); each is combined with
      - {observers: [ndob]}          # every grid point, so runs = grid points × list entries
      - {observers: [gmo], compensation.observer: gmo}

Override keys are dotted paths into the base config (``disturbances.0.mass`` indexes a list);
values are YAML values. Every expanded run is validated up front; the first invalid one is a
:class:`~phantom_ctrl.errors.ConfigError` naming the run and the key.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, field_validator

from phantom_ctrl.errors import ConfigError
from phantom_ctrl.sim.config import parse_config, read_yaml

__all__ = ["SweepConfig", "RunSpec", "Sweep", "load_sweep", "expand", "run_id", "set_path",
           "get_path"]


class SweepConfig(BaseModel):
    """The sweep file's schema (see the module docstring)."""

    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True)
    base: str | dict[str, Any]
    fixed: dict[str, Any] = Field(default_factory=dict)
    grid: dict[str, list[Any]] = Field(default_factory=dict)
    variants: list[dict[str, Any]] = Field(default_factory=list, alias="list")

    @field_validator("grid")
    @classmethod
    def _non_empty(cls, grid: dict[str, list[Any]]) -> dict[str, list[Any]]:
        for key, values in grid.items():
            if not values:
                raise ValueError(f"grid key {key!r} has no values")
        return grid


@dataclass(frozen=True)
class RunSpec:
    """One expanded run of a sweep.

    Attributes:
        index: Position in the sweep's deterministic order (0-based).
        run_id: Stable id: a hash of the run's own overrides (not of ``fixed`` or the base).
        overrides: The run's grid/list overrides, dotted key → value (as written).
        resolved: The validated, fully resolved config (JSON-compatible), what the run executes.
        config_hash: Hash of ``resolved``; a stored result is reused only if it matches.
    """

    index: int
    run_id: str
    overrides: dict[str, Any]
    resolved: dict[str, Any]
    config_hash: str


@dataclass(frozen=True)
class Sweep:
    """A validated sweep: the runs in order and the override keys that vary (column order)."""

    runs: tuple[RunSpec, ...]
    keys: tuple[str, ...]
    source: dict[str, Any]


def _hash(data: Any, n: int = 12) -> str:
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:n]


def run_id(overrides: dict[str, Any]) -> str:
    """Stable run id: 12 hex digits of the SHA-256 of the overrides (independent of key order)."""
    return _hash(overrides)


def set_path(raw: dict[str, Any], key: str, value: Any) -> None:
    """Set ``raw[a][b][c] = value`` for ``key = "a.b.c"``, creating missing sections in place.

    Raises:
        ConfigError: A parent of the key is not a section (or a list index is out of range).
    """
    parts = key.split(".")
    if not all(parts):
        raise ConfigError(f"override {key!r}: empty key part")
    node: Any = raw
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        if isinstance(node, list) and part.isdigit() and int(part) < len(node):
            if last:
                node[int(part)] = value
            else:
                node = node[int(part)]
        elif isinstance(node, dict):
            if last:
                node[part] = value
            else:
                node = node.setdefault(part, {})
        else:
            where = ".".join(parts[:i]) or "<top>"
            raise ConfigError(f"override {key!r}: {where!r} is not a section")


def get_path(data: Any, key: str, default: Any = None) -> Any:
    """``data[a][b][c]`` for ``key = "a.b.c"`` (list indices allowed), or ``default``."""
    node = data
    for part in key.split("."):
        if isinstance(node, dict) and part in node:
            node = node[part]
        elif isinstance(node, list) and part.isdigit() and int(part) < len(node):
            node = node[int(part)]
        else:
            return default
    return node


def _validate(raw: dict[str, Any]) -> dict[str, Any]:
    """Validate a sim or experiment config; return its resolved JSON form."""
    if "experiment" in raw:
        from phantom_ctrl.experiments.registry import parse_experiment

        _, base, params = parse_experiment(raw)
        return {"experiment": raw["experiment"], "base": base.model_dump(mode="json"),
                "params": params.model_dump(mode="json")}
    return parse_config(raw).model_dump(mode="json")


def _combinations(cfg: SweepConfig) -> list[dict[str, Any]]:
    keys = list(cfg.grid)
    points = [dict(zip(keys, vals, strict=True)) for vals in itertools.product(*cfg.grid.values())]
    variants = cfg.variants or [{}]
    out = []
    for point in points:
        for variant in variants:
            both = set(point) & set(variant)
            if both:
                raise ConfigError(f"invalid sweep config: {sorted(both)[0]!r} is in both "
                                  "grid and list")
            out.append({**point, **variant})
    return out


def _describe(overrides: dict[str, Any]) -> str:
    return ", ".join(f"{k}={json.dumps(v)}" for k, v in overrides.items()) or "no overrides"


def expand(cfg: SweepConfig, base_raw: dict[str, Any]) -> Sweep:
    """Expand a sweep into validated runs, in deterministic order.

    Args:
        cfg: The sweep config.
        base_raw: The base config as a raw mapping (already read from its file).

    Raises:
        ConfigError: The first run whose config is invalid, naming the run and the key, or
            two runs with identical overrides.
    """
    fixed = copy.deepcopy(base_raw)
    for key, value in cfg.fixed.items():
        set_path(fixed, key, copy.deepcopy(value))
    combos = _combinations(cfg)
    runs: list[RunSpec] = []
    seen: dict[str, int] = {}
    for index, overrides in enumerate(combos):
        rid = run_id(overrides)
        if rid in seen:
            raise ConfigError(f"invalid sweep config: runs {seen[rid] + 1} and {index + 1} have "
                              f"the same overrides ({_describe(overrides)})")
        seen[rid] = index
        raw = copy.deepcopy(fixed)
        try:
            for key, value in overrides.items():
                set_path(raw, key, copy.deepcopy(value))
            resolved = _validate(raw)
        except ConfigError as exc:
            raise ConfigError(f"sweep run {index + 1}/{len(combos)} ({_describe(overrides)}): "
                              f"{exc}") from None
        runs.append(RunSpec(index, rid, overrides, resolved, _hash(resolved, 16)))
    keys = list(dict.fromkeys(k for combo in combos for k in combo))
    return Sweep(tuple(runs), tuple(keys), cfg.model_dump(mode="json", by_alias=True))


def _read_base(base: str | dict[str, Any], base_dir: Path) -> dict[str, Any]:
    if isinstance(base, dict):
        return copy.deepcopy(base)
    path = Path(base)
    raw = read_yaml(path if path.is_absolute() else base_dir / path)
    if not isinstance(raw, dict):
        raise ConfigError(f"base config {base}: must be a mapping at the top level")
    return raw


def load_sweep(source: str | Path | dict[str, Any], base_dir: str | Path | None = None) -> Sweep:
    """Read, expand and validate a sweep config.

    Args:
        source: Path to the sweep YAML, or the sweep as a raw mapping.
        base_dir: Folder a relative ``base`` path is resolved against; defaults to the sweep
            file's folder (or the working directory for a mapping).

    Raises:
        ConfigError: Missing file, malformed YAML, unknown key, or an invalid run.
    """
    if isinstance(source, dict):
        raw, folder = source, Path(base_dir or ".")
    else:
        raw, folder = read_yaml(source), Path(base_dir or Path(source).parent)
    try:
        cfg = parse_config(raw, SweepConfig)
    except ConfigError as exc:
        raise ConfigError(str(exc).replace("invalid config", "invalid sweep config")) from None
    sweep = expand(cfg, _read_base(cfg.base, folder))
    return Sweep(sweep.runs, sweep.keys, {**sweep.source, "base_dir": str(folder.resolve())})
