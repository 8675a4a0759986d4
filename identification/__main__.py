"""``python -m identification --config FILE.yaml [--out DIR]``."""

from __future__ import annotations

import argparse
import sys

from identification.config import load_identification_config
from identification.pipeline import format_table, run_identification, write_result
from phantom_ctrl.errors import PhantomCtrlError
from phantom_ctrl.resources import resolve_config


def main(argv: list[str] | None = None) -> int:
    """Run an identification config, print the table, write the identified-model file.

    Returns:
        0 on success, 2 on a configuration or model error (one line on stderr, no output).
    """
    parser = argparse.ArgumentParser(prog="python -m identification", description=__doc__)
    parser.add_argument("--config", required=True, help="YAML config or shipped name")
    parser.add_argument("--out", default=".", help="output directory (default: .)")
    args = parser.parse_args(argv)
    try:
        cfg = load_identification_config(resolve_config(args.config))
        result = run_identification(cfg)
    except PhantomCtrlError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(format_table(result))
    path = write_result(result, args.out, cfg.output)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
