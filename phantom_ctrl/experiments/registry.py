"""Experiments by name, and the CLI path for configs with a top-level ``experiment:`` key.

An experiment config has three keys::

    experiment: fig3_observers   # which experiment
    base: {...}                  # a simulation config (SimConfig), the template of every run
    params: {...}                # the experiment's own parameters (validated by it)
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import Any

from phantom_ctrl.errors import ConfigError
from phantom_ctrl.sim.config import SimConfig, parse_config

__all__ = ["EXPERIMENTS", "experiment_module", "parse_experiment", "run_experiment_cli"]

EXPERIMENTS = {
    "fig3_observers": "phantom_ctrl.experiments.paper.fig3_observers",
    "framework": "phantom_ctrl.experiments.paper.framework",
    "fig4_networks": "phantom_ctrl.experiments.paper.fig4_networks",
    "fig5_fig6_model_error": "phantom_ctrl.experiments.paper.fig5_fig6_model_error",
    "learning_curve": "phantom_ctrl.experiments.paper.learning_curve",
    "fig7_virtual_fixture": "phantom_ctrl.experiments.paper.fig7_virtual_fixture",
    "hri_setpoint": "phantom_ctrl.experiments.studies.hri_setpoint",
    "sensing": "phantom_ctrl.experiments.studies.sensing",
    "generalisation": "phantom_ctrl.experiments.studies.generalisation",
    "collision_detection": "phantom_ctrl.experiments.studies.collision_detection",
    "real_like_panda": "phantom_ctrl.experiments.studies.real_like_panda",
    "sample_log": "phantom_ctrl.experiments.studies.sample_log",
}


def experiment_module(name: str) -> Any:
    """The module implementing experiment ``name``."""
    if name not in EXPERIMENTS:
        raise ConfigError(f"experiment: unknown experiment {name!r}; available: "
                          f"{', '.join(sorted(EXPERIMENTS))}")
    return importlib.import_module(EXPERIMENTS[name])


def parse_experiment(raw: dict) -> tuple[Any, SimConfig, Any]:
    """Validate an experiment config: (module, base SimConfig, params)."""
    unknown = set(raw) - {"experiment", "base", "params"}
    if unknown:
        raise ConfigError(f"invalid config: {sorted(unknown)[0]}: unknown key")
    mod = experiment_module(str(raw["experiment"]))
    base_raw = raw.get("base") or {}
    try:
        base = parse_config(base_raw)
    except ConfigError as exc:
        raise ConfigError(str(exc).replace("invalid config: ", "invalid config: base.")) from None
    try:
        params = parse_config(raw.get("params") or {}, mod.Params)
    except ConfigError as exc:
        raise ConfigError(str(exc).replace("invalid config: ", "invalid config: params.")) from None
    return mod, base, params


def run_experiment_cli(raw: dict, out: Path, progress: bool = True) -> str:
    """Run the experiment a config names, write its outputs atomically, return a summary."""
    import json

    from phantom_ctrl.io.output import atomic_output, write_json, write_yaml
    from phantom_ctrl.sim.sanity import experiment_warnings, print_warnings

    mod, base, params = parse_experiment(raw)
    with atomic_output(out, kind="experiment") as tmp:  # checks --out before the work
        result = mod.run(params, base, progress=progress)
        write_yaml(tmp / "config.yaml", {
            "experiment": raw["experiment"],
            "base": base.model_dump(mode="json"),
            "params": params.model_dump(mode="json"),
        })
        summary = mod.write(result, tmp)
        warnings = experiment_warnings(base, result)
        metrics_file = tmp / "metrics.json"
        if metrics_file.is_file():  # the warnings beside the experiment's own metrics
            metrics = json.loads(metrics_file.read_text())
            if isinstance(metrics, dict):
                metrics["warnings"] = warnings
                write_json(metrics_file, metrics)
    print_warnings(warnings)
    return summary
