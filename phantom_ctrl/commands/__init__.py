"""The command line: ``phantom-ctrl``, one entry point for every tool of the package.

``phantom-ctrl SUBCOMMAND [ARGS ...]`` hands ``ARGS`` unchanged to the ``main(argv, prog)`` of
the module the subcommand names (:data:`SUBCOMMANDS`), so ``phantom-ctrl sim --config
framework`` and ``python -m phantom_ctrl.sim --config framework`` behave identically; only the
usage line of ``--help`` names the command it was called as. A subcommand whose
module is not part of this installation prints ``error: …`` and exits with status 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Callable

from phantom_ctrl.commands.errors import error

__all__ = ["SUBCOMMANDS", "main"]

# subcommand → ("module:function", one-line help); the function is main(argv, prog) -> exit
# status, prog the name its usage line shows.
SUBCOMMANDS: dict[str, tuple[str, str]] = {
    name: (f"phantom_ctrl.commands.{name}:main", help_text) for name, help_text in (
        ("sim", "run a config: one simulation, a batch or an experiment"),
        ("reproduce", "regenerate every paper figure and REPORT.md"),
        ("sweep", "run a sweep of config overrides (joblib, Dask)"),
        ("learn", "learn the internal disturbance from recorded logs"),
        ("export", "export a trained network (ONNX, C99 header)"),
        ("viz", "animate a log in Meshcat (HTML or live)"),
        ("identify", "excitation design + base-parameter fit"),
    )
}


def _version() -> str:
    from phantom_ctrl import __version__

    return __version__


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="phantom-ctrl",
        description="One command for every tool of phantom_ctrl.",
        epilog="'phantom-ctrl SUBCOMMAND --help' shows the options of a subcommand.",
    )
    p.add_argument("--version", action="version", version=f"phantom-ctrl {_version()}")
    sub = p.add_subparsers(dest="subcommand", metavar="SUBCOMMAND", required=True)
    for name, (_, help_text) in SUBCOMMANDS.items():
        sub.add_parser(name, help=help_text, add_help=False)
    return p


def _load(target: str) -> Callable[..., int] | None:
    """The function ``module:function`` names, or None if that module is not installed."""
    module_name, _, function = target.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        missing = exc.name or ""
        if module_name != missing and not module_name.startswith(missing + "."):
            raise  # a dependency of the module is missing: a real error, not an absent command
        return None
    return getattr(module, function)


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``phantom-ctrl``; returns the process exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = _parser()
    if not argv or argv[0] not in SUBCOMMANDS:
        parser.parse_args(argv)  # --help, --version, or an error naming the subcommands
        return 2
    name, rest = argv[0], argv[1:]
    run = _load(SUBCOMMANDS[name][0])
    if run is None:
        return error(f"subcommand {name!r} is not available in this installation")
    return int(run(rest, prog=f"phantom-ctrl {name}"))
