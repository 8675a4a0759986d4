"""``python -m identification --config FILE.yaml [--out DIR]`` (``phantom-ctrl identify``)."""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

from identification.config import load_identification_config
from identification.pipeline import format_table, run_identification, write_result
from phantom_ctrl.commands.errors import interrupted, run_guarded
from phantom_ctrl.errors import ModelWarning
from phantom_ctrl.io.output import atomic_output
from phantom_ctrl.resources import resolve_config

__all__ = ["main"]


def main(argv: list[str] | None = None, prog: str | None = None) -> int:
    """Run an identification config, print the table, write the identified-model file.

    Args:
        argv: The arguments (default: the command line's).
        prog: The name in the usage line (default ``python -m identification``).

    Returns:
        0 on success, 2 on a configuration, model or output-folder error (one line on
        stderr, no output), 128 + the signal number on SIGINT/SIGTERM.
    """
    parser = argparse.ArgumentParser(
        prog=prog or "python -m identification",
        description="Excitation design and base-parameter identification of a robot model.")
    parser.add_argument("--config", required=True, help="YAML config or shipped name")
    parser.add_argument("--out", default=None,
                        help="output folder (default: out/<config name>)")
    args = parser.parse_args(argv)
    return run_guarded(lambda: _run(args), on_interrupt=interrupted())


def _run(args: argparse.Namespace) -> int:
    out = Path(args.out) if args.out else Path("out") / Path(args.config).stem
    cfg = load_identification_config(resolve_config(args.config))
    with atomic_output(out, kind="identification") as tmp:  # checks --out first
        with warnings.catch_warnings():  # the model's load warnings: printed below
            warnings.simplefilter("ignore", ModelWarning)
            result = run_identification(cfg)
        path = write_result(result, tmp, cfg.output)
    print(format_table(result))
    for line in result.regressor.robot.load_warnings:
        print(f"warning: {line}", file=sys.stderr)
    print(f"wrote {out / path.name}")
    return 0
