"""The framework on an identified estimate model versus the paper's 10 % scaled model.

``python -m identification.compare --identified FILE [--quick]`` runs the framework of
``configs/framework.yaml`` twice — once with the paper's estimate (Ŝ = 0.9 S, ĝ = 0.9 g) and
once with the identified model's Ŝ, ĝ (M̂ = 1e-3·I in both, as in the paper) — and reports for
each: the internal residual left for the network (RMS of τ_int in the training data), the
learned model's remaining residual on the test sets (RMS of NN − τ_int) and the
external-disturbance NRMSE per joint.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from phantom_ctrl.errors import PhantomCtrlError

__all__ = ["Comparison", "compare_framework", "format_comparison", "main"]


@dataclass(frozen=True)
class Comparison:
    """Per estimate model (``scaled``, ``identified``): residuals [N·m] and NRMSE per joint."""

    train_residual_Nm: dict[str, np.ndarray]
    nn_residual_Nm: dict[str, dict[str, np.ndarray]]
    nrmse: dict[str, dict[str, np.ndarray]]


def _rms(a: np.ndarray) -> np.ndarray:
    return np.sqrt(np.mean(np.square(a), axis=0))


def compare_framework(identified: str | Path, quick: bool = False) -> Comparison:
    """Run the framework with the scaled and with the identified estimate model."""
    from phantom_ctrl.experiments.paper import framework as fw
    from phantom_ctrl.reproduce import load_experiment
    from phantom_ctrl.sim.config import parse_config

    path = Path(identified)
    if not path.is_file():
        raise PhantomCtrlError(f"identified-model file not found: {path}")
    _, base, params = load_experiment("framework", quick)
    raw = base.model_dump(mode="json")
    raw["estimate"] = {"identified": str(path), "mass_matrix": 1e-3}
    bases = {"scaled": base, "identified": parse_config(raw)}
    train_res, nn_res, nrmse = {}, {}, {}
    for name, b in bases.items():
        result = fw.run(params, b)
        train_res[name] = _rms(result.train.tau_int)
        nn_res[name] = {k: _rms((log["tau_nn"] - log["tau_int"])[:, 0])
                        for k, log in result.tests.items()}
        nrmse[name] = {k: m.nrmse for k, m in result.metrics.items()}
    return Comparison(train_res, nn_res, nrmse)


def format_comparison(c: Comparison) -> str:
    """Markdown table of the comparison (units in the header)."""
    rows = ["| estimate model | test set | τ_int RMS in training [N·m] | NN − τ_int RMS [N·m] | "
            "τ̂_ext NRMSE per joint [%] |", "|---|---|---|---|---|"]
    for name in c.nrmse:
        for ts in c.nrmse[name]:
            tr = ", ".join(f"{x:.1e}" for x in c.train_residual_Nm[name])
            nn = ", ".join(f"{x:.1e}" for x in c.nn_residual_Nm[name][ts])
            nr = ", ".join(f"{100 * x:.1f}" for x in c.nrmse[name][ts])
            rows.append(f"| {name} | {ts} | {tr} | {nn} | {nr} |")
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status (2 on bad input)."""
    p = argparse.ArgumentParser(prog="python -m identification.compare", description=__doc__)
    p.add_argument("--identified", required=True, help="identified-model file (YAML)")
    p.add_argument("--quick", action="store_true", help="small data (8 trajectories of 10 s)")
    args = p.parse_args(argv)
    try:
        comparison = compare_framework(args.identified, args.quick)
    except PhantomCtrlError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(format_comparison(comparison))
    return 0


if __name__ == "__main__":
    sys.exit(main())
