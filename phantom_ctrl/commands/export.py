"""``python -m phantom_ctrl.export --model model.joblib [--onnx F.onnx] [--c-header F.h]``.

Exports the learned model the framework wrote to a float64 ONNX graph and/or a C99 header
(docs/export.md). Bad input exits with status 2 and one ``error:`` line on stderr, and writes
no file.
"""

from __future__ import annotations

import argparse

from phantom_ctrl.commands.errors import run_guarded

__all__ = ["main"]


def _parser(prog: str | None = None) -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog=prog or "python -m phantom_ctrl.export",
        description="Export a trained network (model.joblib) to a float64 ONNX graph and/or a "
        "C99 header. Bad input exits with status 2 and one 'error:' line, writing no file.")
    p.add_argument("--model", required=True,
                   help="model.joblib written by the framework or by phantom_ctrl.learn")
    p.add_argument("--onnx", default=None, metavar="FILE", help="ONNX file to write")
    p.add_argument("--c-header", default=None, metavar="FILE", help="C99 header to write")
    return p


def main(argv: list[str] | None = None, prog: str | None = None) -> int:
    """Entry point; returns the process exit status (0 on success, 2 on bad input).

    ``prog`` is the name in the usage line.
    """
    args = _parser(prog).parse_args(argv)
    return run_guarded(lambda: _run(args))


def _run(args: argparse.Namespace) -> int:
    from phantom_ctrl.export.files import check_outputs, load_model, write_exports

    check_outputs(args.onnx, args.c_header)  # before the (slow) model load
    net = write_exports(load_model(args.model), onnx=args.onnx, c_header=args.c_header)
    written = ", ".join(p for p in (args.onnx, args.c_header) if p is not None)
    print(f"exported {net.kind} {net.sizes}; input: {net.input_doc()}; "
          f"output: {net.output_doc()}")
    print(f"wrote {written}")
    return 0
