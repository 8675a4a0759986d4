"""``python -m phantom_ctrl.learn --config FILE --log PATH [--log PATH …] --out DIR``.

Learns the internal-disturbance model from recorded logs (docs/learn_from_logs.md). A bad
config or log exits with status 2 and one ``error:`` line on stderr, writing nothing.
"""

from __future__ import annotations

import argparse
import warnings
from pathlib import Path

from phantom_ctrl.commands.errors import interrupted, run_guarded
from phantom_ctrl.errors import ModelWarning

__all__ = ["main"]


def _parser(prog: str | None = None) -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog=prog or "python -m phantom_ctrl.learn",
        description="Learn the internal disturbance from recorded logs (CSV, Parquet, ROS 2 "
        "bags): identification, observer replay, network; the output folder is the estimator.")
    p.add_argument("--config", required=True, help="YAML config (robot, estimate, observers, "
                   "model, topic, dt) or the name of a shipped one (learn_phantom)")
    p.add_argument("--log", dest="logs", action="append", required=True, metavar="PATH",
                   help="a CSV/Parquet log, a ROS 2 bag (directory, .db3, .mcap) or the name "
                   "of a shipped sample log (phantom_sample.csv, phantom_sample_bag); "
                   "repeatable")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a config value, e.g. --set dt=0.002 (repeatable)")
    p.add_argument("--holdout", type=float, default=None, metavar="FRACTION",
                   help="hold out the last FRACTION of each log in time (never trained on; "
                   "evaluated); overrides the config's holdout")
    p.add_argument("--test-log", dest="test_logs", action="append", default=[], metavar="PATH",
                   help="a log used for evaluation only (repeatable)")
    p.add_argument("--quiet", action="store_true",
                   help="no progress lines and no training progress bar")
    return p


def _summary(metrics: dict) -> str:
    from phantom_ctrl.learn.pipeline import evaluation_table

    files = metrics["files"].values()
    dup = sum(f["duplicate_stamps"] for f in files)
    rep = sum(f["repeated_samples"] for f in files)
    lines = [f"{len(metrics['files'])} log(s), {metrics['n_segments']} segment(s), "
             f"{metrics['n_gaps']} gap(s), {dup} duplicate stamp(s) and {rep} repeated "
             f"sample(s) dropped; {metrics['n_heldout_samples']} held-out samples"]
    lines += [f"warning: {w}" for w in metrics.get("robot_warnings", [])]
    ident = metrics.get("identification")
    if ident is not None:
        res = ", ".join(f"{x:.3g}" for x in ident["residual_rms_Nm"])
        lines.append(f"identified {ident['n_base_parameters']} base parameters on "
                     f"{ident['n_rows']} rows (condition number {ident['condition_number']:.3g}, "
                     f"physically consistent: {ident['physically_consistent']}); filtered "
                     f"residual per joint [{res}] N·m")
        lines += [f"warning: {w.removeprefix('identify: ')}" for w in ident["warnings"]]
    if "train_rmse_Nm" in metrics:
        rmse = ", ".join(f"{x:.3g}" for x in metrics["train_rmse_Nm"])
        lines.append(f"network trained on {metrics['n_train_samples']} of "
                     f"{metrics['n_samples']} samples (target tau_hat_{metrics['observer']}) "
                     f"in {metrics['train_seconds']:.1f} s; training RMSE per joint [{rmse}] N·m")
    gate = metrics.get("network_gate")
    if gate is not None:
        used = [str(i + 1) for i, k in enumerate(gate["keep"]) if k]
        pairs = ", ".join(f"{a:.3g}→{b:.3g}" for a, b in zip(gate["rms_without_Nm"],
                                                            gate["rms_with_Nm"], strict=True))
        lines.append(f"network used on joint(s) {', '.join(used) or 'none'} (it must lower the "
                     f"calibration slice's RMS per joint: {pairs} N·m)")
    lines.append(evaluation_table(metrics))
    return "\n".join(lines)


def main(argv: list[str] | None = None, prog: str | None = None) -> int:
    """Entry point; returns the process exit status (``prog``: the name in the usage line).

    A model's load warnings are ``warning: …`` lines of the summary, not Python warnings.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ModelWarning)
        return _main(argv, prog)


def _main(argv: list[str] | None, prog: str | None) -> int:
    args = _parser(prog).parse_args(argv)
    return run_guarded(lambda: _run(args), on_interrupt=interrupted(status=130))


def _run(args: argparse.Namespace) -> int:
    from phantom_ctrl.learn.config import load_learn_config
    from phantom_ctrl.learn.pipeline import learn_from_logs
    from phantom_ctrl.resources import resolve_config

    overrides = list(args.overrides)
    if args.holdout is not None:
        overrides.append(f"holdout={args.holdout}")
    cfg = load_learn_config(resolve_config(args.config), overrides)
    result = learn_from_logs(cfg, args.logs, out=Path(args.out), test_paths=args.test_logs,
                             quiet=args.quiet)
    print(_summary(result.metrics))
    print(f"outputs written to {args.out}")
    return 0
