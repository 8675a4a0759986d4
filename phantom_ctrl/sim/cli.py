"""Running one simulation config from the command line: run it and write its outputs.

The command itself (``python -m phantom_ctrl.sim``) is :mod:`phantom_ctrl.cli`, which hands a
config without an ``experiment:`` key to :func:`run_simulation_cli`.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["run_simulation_cli"]


def run_simulation_cli(raw: dict, out: Path, progress: bool) -> str:
    """Run one simulation config and write DIR/config.yaml, logs, metrics.json."""
    import numpy as np

    from phantom_ctrl import __version__
    from phantom_ctrl.sim.build import build
    from phantom_ctrl.sim.config import parse_config
    from phantom_ctrl.sim.metrics import format_summary, summarize
    from phantom_ctrl.sim.output import atomic_output, write_json, write_yaml
    from phantom_ctrl.sim.sanity import print_warnings, sanity_warnings

    cfg = parse_config(raw)
    resolved = cfg.model_dump(mode="json")
    with atomic_output(out) as tmp:  # checks --out before the work
        built = build(cfg, metadata={"config": resolved, "version": __version__})
        log = built.simulation.run(
            built.q0, built.v0, rng=np.random.default_rng(cfg.sim.seed), progress=progress
        )
        metrics = summarize(log)
        metrics["warnings"] = sanity_warnings(built, log)
        write_yaml(tmp / "config.yaml", resolved)
        if log.n_runs == 1:
            log.to_parquet(tmp / "log.parquet")
        else:
            for b in range(log.n_runs):
                log.to_parquet(tmp / f"run_{b:03d}.parquet", b)
        write_json(tmp / "metrics.json", metrics)
    print_warnings(metrics["warnings"])
    return format_summary(metrics)
