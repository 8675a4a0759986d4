"""``python -m phantom_ctrl.learn --config FILE --log PATH [--log PATH …] --out DIR``.

Learns the internal-disturbance model from recorded logs (docs/learn_from_logs.md). A bad
config or log exits with status 2 and one ``error:`` line on stderr, writing nothing.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from phantom_ctrl.errors import PhantomCtrlError

__all__ = ["main"]


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m phantom_ctrl.learn",
                                description=__doc__.split("\n")[0])
    p.add_argument("--config", required=True, help="YAML config (robot, estimate, observers, "
                   "model, topic, dt)")
    p.add_argument("--log", dest="logs", action="append", required=True, metavar="PATH",
                   help="a CSV/Parquet log or a ROS 2 bag (directory, .db3, .mcap); repeatable")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a config value, e.g. --set dt=0.002 (repeatable)")
    return p


def _summary(metrics: dict) -> str:
    rmse = ", ".join(f"{x:.3g}" for x in metrics["train_rmse_Nm"])
    return (f"{len(metrics['files'])} log(s), {metrics['n_segments']} segment(s), "
            f"{metrics['n_gaps']} gap(s); trained on {metrics['n_train_samples']} of "
            f"{metrics['n_samples']} samples (target tau_hat_{metrics['observer']}); "
            f"training RMSE per joint [{rmse}] N·m")


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the process exit status."""
    args = _parser().parse_args(argv)
    try:
        from phantom_ctrl.learn.config import load_learn_config
        from phantom_ctrl.learn.pipeline import learn_from_logs
        from phantom_ctrl.resources import resolve_config

        cfg = load_learn_config(resolve_config(args.config), args.overrides)
        result = learn_from_logs(cfg, args.logs, out=Path(args.out))
    except PhantomCtrlError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
    print(_summary(result.metrics))
    print(f"outputs written to {args.out}")
    return 0
