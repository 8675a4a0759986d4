"""``python -m phantom_ctrl.reproduce [--quick] [--out DIR] [--docs-images [DIR]]``.

Every paper figure and REPORT.md (:func:`phantom_ctrl.reproduce.reproduce`), or every image of
the documentation (:func:`phantom_ctrl.docs_images.generate`).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from phantom_ctrl.commands.errors import interrupted, run_guarded

__all__ = ["main"]


def main(argv: list[str] | None = None, prog: str | None = None) -> int:
    """Entry point; returns the exit status (``prog``: the name in the usage line)."""
    p = argparse.ArgumentParser(prog=prog or "python -m phantom_ctrl.reproduce",
                                description="Regenerate every paper figure and REPORT.md.")
    p.add_argument("--quick", action="store_true",
                   help="short runs and small data: every figure and table, quickly")
    p.add_argument("--out", default="out/reproduce", help="output folder")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.add_argument("--docs-images", nargs="?", const="docs/img", default=None, metavar="DIR",
                   help="regenerate every image of the documentation into DIR (default "
                   "docs/img) from a quick run, the 3D replays and a realistic Panda log")
    args = p.parse_args(argv)
    # SIGINT, or SIGTERM while the outputs are open: "interrupted"
    return run_guarded(lambda: _run(args), on_interrupt=interrupted())


def _run(args: argparse.Namespace) -> int:
    if args.docs_images is not None:
        from phantom_ctrl.docs_images import generate

        written = generate(args.docs_images, progress=not args.quiet)
        print(f"{len(written)} images written to {args.docs_images}")
        return 0
    from phantom_ctrl.reproduce import reproduce

    report = reproduce(Path(args.out), args.quick, progress=not args.quiet)
    print(f"report written to {report}")
    return 0

