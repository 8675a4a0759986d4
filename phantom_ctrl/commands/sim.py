"""``python -m phantom_ctrl.sim --config FILE.yaml|NAME [--out DIR] [--set key=value ...]``.

A config with a top-level ``experiment:`` key runs that experiment (collect → train →
evaluate, figures); any other config is one simulation (one run or a batch). ``--config NAME``
runs a shipped config by name when no such file exists; ``--list-configs`` lists them. Bad
input exits with status 2 and one line on stderr, and leaves no partial outputs. This module sits
above the simulator and the experiments, which it dispatches to.
"""

from __future__ import annotations

import argparse
import warnings
from pathlib import Path

from phantom_ctrl.commands.errors import interrupted, run_guarded
from phantom_ctrl.errors import ModelWarning, PhantomCtrlError
from phantom_ctrl.resources import resolve_config, shipped_configs

__all__ = ["main", "run_simulation_cli"]


def _parser(prog: str | None = None) -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog=prog or "python -m phantom_ctrl.sim",
        description="Run a config: one simulation (one run or a batch), or the experiment a "
        "config with a top-level 'experiment:' key names.",
    )
    p.add_argument("--config", help="YAML config file, or the name of a shipped config")
    p.add_argument("--list-configs", action="store_true", help="list the shipped configs")
    p.add_argument("--out", default=None, help="output folder (default: out/<config name>)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a config value, e.g. --set sim.duration=2 (repeatable)")
    p.add_argument("--quiet", action="store_true",
                   help="no progress bars (the simulation and the training)")
    return p


def main(argv: list[str] | None = None, prog: str | None = None) -> int:
    """Entry point; returns the process exit status (``prog``: the name in the usage line).

    A model's load warnings are printed as ``warning: …`` lines (the checks' report), not as
    Python warnings.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ModelWarning)
        return _main(argv, prog)


def _main(argv: list[str] | None, prog: str | None) -> int:
    parser = _parser(prog)
    args = parser.parse_args(argv)
    if args.list_configs:
        print("\n".join(shipped_configs()))
        return 0
    if args.config is None:
        parser.error("the following arguments are required: --config")
    # a size no limit caught: one line, nothing written; SIGINT, or SIGTERM while outputs
    # are open: "interrupted"
    return run_guarded(lambda: _run(args), also={MemoryError: _memory},
                       on_interrupt=interrupted())


def _memory(exc: BaseException) -> str:
    return f"not enough memory for this run ({exc})"


def _run(args: argparse.Namespace) -> int:
    from phantom_ctrl.sim.config import apply_overrides, read_yaml

    raw = apply_overrides(read_yaml(resolve_config(args.config)), args.overrides)
    if not isinstance(raw, dict):
        raise PhantomCtrlError("config must be a mapping at the top level")
    out = Path(args.out) if args.out else Path("out") / Path(args.config).stem
    if "experiment" in raw:
        from phantom_ctrl.experiments.registry import run_experiment_cli

        summary = run_experiment_cli(raw, out, progress=not args.quiet)
    else:
        summary = run_simulation_cli(raw, out, progress=not args.quiet)
    print(summary)
    print(f"outputs written to {out}")
    return 0


def run_simulation_cli(raw: dict, out: Path, progress: bool) -> str:
    """Run one simulation config and write DIR/config.yaml, logs, metrics.json."""
    import numpy as np

    from phantom_ctrl import __version__
    from phantom_ctrl.io.output import atomic_output, write_json, write_yaml
    from phantom_ctrl.sim.build import build
    from phantom_ctrl.sim.config import parse_config
    from phantom_ctrl.sim.metrics import format_summary, summarize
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
