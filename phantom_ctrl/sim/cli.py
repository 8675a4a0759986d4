"""``python -m phantom_ctrl.sim --config FILE.yaml [--out DIR] [--set key=value ...]``.

A config with a top-level ``experiment:`` key runs that experiment (collect → train →
evaluate, figures); any other config is one simulation (one run or a batch). Bad input exits
with status 2 and one line on stderr, and leaves no partial outputs.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from phantom_ctrl.errors import PhantomCtrlError

__all__ = ["main"]


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m phantom_ctrl.sim", description=__doc__.split("\n")[0]
    )
    p.add_argument("--config", required=True, help="YAML config file")
    p.add_argument("--out", default=None, help="output folder (default: out/<config name>)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a config value, e.g. --set sim.duration=2 (repeatable)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def run_simulation_cli(raw: dict, out: Path, progress: bool) -> str:
    """Run one simulation config and write DIR/config.yaml, logs, metrics.json."""
    import numpy as np

    from phantom_ctrl import __version__
    from phantom_ctrl.sim.build import build
    from phantom_ctrl.sim.config import parse_config
    from phantom_ctrl.sim.metrics import format_summary, summarize
    from phantom_ctrl.sim.output import atomic_output, write_json, write_yaml

    cfg = parse_config(raw)
    resolved = cfg.model_dump(mode="json")
    built = build(cfg, metadata={"config": resolved, "version": __version__})
    log = built.simulation.run(
        built.q0, built.v0, rng=np.random.default_rng(cfg.sim.seed), progress=progress
    )
    metrics = summarize(log)
    with atomic_output(out) as tmp:
        write_yaml(tmp / "config.yaml", resolved)
        if log.n_runs == 1:
            log.to_parquet(tmp / "log.parquet")
        else:
            for b in range(log.n_runs):
                log.to_parquet(tmp / f"run_{b:03d}.parquet", b)
        write_json(tmp / "metrics.json", metrics)
    return format_summary(metrics)


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the process exit status."""
    args = _parser().parse_args(argv)
    try:
        from phantom_ctrl.sim.config import apply_overrides, read_yaml

        raw = apply_overrides(read_yaml(args.config), args.overrides)
        if not isinstance(raw, dict):
            raise PhantomCtrlError("config must be a mapping at the top level")
        out = Path(args.out) if args.out else Path("out") / Path(args.config).stem
        if "experiment" in raw:
            from phantom_ctrl.experiments.registry import run_experiment_cli

            summary = run_experiment_cli(raw, out, progress=not args.quiet)
        else:
            summary = run_simulation_cli(raw, out, progress=not args.quiet)
    except PhantomCtrlError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
    print(summary)
    print(f"outputs written to {out}")
    return 0
