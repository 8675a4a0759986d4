"""Many configs in parallel: joblib processes locally, or a Dask distributed cluster.

``python -m phantom_ctrl.sweep --config SWEEP.yaml [--out DIR] [--scheduler ADDRESS |
--local-cluster N] [--n-jobs N]`` expands a sweep config (see :mod:`phantom_ctrl.sweep.spec`)
into runs, executes the ones not already stored in ``DIR/runs/``, and writes one row per run
to ``DIR/sweep.parquet``: ``run_id, status, error, computed, wall_s``, the override values
(e.g. ``estimate.model_error``) and the flattened metrics, units in the names (e.g.
``tracking_rms_mm``, ``tau_hat_ndob_rms_error_Nm_j2``). A failed run is an ``error`` row and
does not stop the others; when runs failed the command prints the summary and exits with
status 1. A bad sweep config, or an ``--out`` that is a file or a non-empty folder phantom_ctrl
did not write, exits with status 2 and one line on stderr before any run starts.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from phantom_ctrl.commands.errors import error, interrupted, run_guarded
from phantom_ctrl.io.output import handle_sigterm
from phantom_ctrl.resources import resolve_config
from phantom_ctrl.sweep.core import run_sweep, summary

__all__ = ["main"]


def _parser(prog: str | None = None) -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=prog or "python -m phantom_ctrl.sweep",
                                description=__doc__.split("\n")[0])
    p.add_argument("--config", required=True, help="sweep YAML file")
    p.add_argument("--out", default=None, help="output folder (default: out/<config name>)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="run on a Dask distributed scheduler, e.g. tcp://10.0.0.5:8786")
    where.add_argument("--local-cluster", type=int, default=None, metavar="N",
                       help="start a loopback-only Dask LocalCluster with N worker processes")
    p.add_argument("--n-jobs", type=int, default=-1,
                   help="local parallel jobs (default -1: all cores; ignored on Dask)")
    p.add_argument("--retry-failed", action="store_true", help="recompute stored failed runs")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def main(argv: list[str] | None = None, prog: str | None = None) -> int:
    """Entry point; returns the process exit status (2 for a bad sweep config).

    ``prog`` is the name in the usage line.
    """
    args = _parser(prog).parse_args(argv)
    out = Path(args.out) if args.out else Path("out") / Path(args.config).stem

    def body() -> int:
        with handle_sigterm():
            result = run_sweep(resolve_config(args.config), out, n_jobs=args.n_jobs,
                               scheduler=args.scheduler, local_cluster=args.local_cluster,
                               progress=not args.quiet, retry_failed=args.retry_failed)
        print(summary(result))
        if result.n_failed:
            return error(f"{result.n_failed} of {len(result.table)} runs failed (see above; "
                         f"rerun with --retry-failed to recompute them)", 1)
        return 0

    # OSError: e.g. an unreachable --scheduler; SIGINT, or SIGTERM (see handle_sigterm)
    return run_guarded(body, also={OSError: _named},
                       on_interrupt=interrupted("interrupted (finished runs are stored; rerun "
                                                "to resume)"))


def _named(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {exc}"

