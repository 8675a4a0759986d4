"""benchmarks/bench_sim.py runs on short horizons and measures the engine each label names.

Run in-process (its ``main`` with the arguments of a short run), so it reuses the loops this
test process has compiled; the script's own command line is the same ``argparse`` call.
"""

import importlib.util
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _bench_sim():
    spec = importlib.util.spec_from_file_location("bench_sim", ROOT / "benchmarks/bench_sim.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_bench_sim_reports_both_engines_with_units(monkeypatch, capsys):
    monkeypatch.chdir(ROOT)  # the script reads configs/ relative to the checkout
    monkeypatch.setattr(sys, "argv", [
        "bench_sim.py", "--single-s", "0.2", "--batch-s", "0.1", "--batch", "3",
        "--repeats", "1", "--observer-s", "0.2", "--observers", "ndob"])
    _bench_sim().main()
    out = capsys.readouterr().out
    # every case prints its cost per period [µs] and its real-time factor
    assert len(re.findall(r"per period\s+best\s+[\d.]+ µs", out)) == 6
    assert len(re.findall(r"real-time factor best\s+[\d.]+×", out)) == 6
    # the labels say which engine ran, and the run's own metadata agrees
    for line in out.splitlines():
        if "robot.backend: pinocchio" in line:
            assert line.endswith("[numpy]"), line
        if "sim.engine: auto (compiled)" in line or "sim.threads: 0" in line:
            assert line.endswith("[compiled]"), line
    assert "3 exciting trajectories" in out and "tracking RMS" in out
    # the per-observer table has the row asked for, with its cost on both engines [µs]: one
    # observer whose loop the other tests compile too (each row is a loop of its own; the
    # script's default is none and every observer, each row's extra cost over none beside it)
    rows = [line for line in out.splitlines() if re.match(r"  (none|ndob|gmo) ", line)]
    assert [line.split()[0] for line in rows] == ["ndob"]
    assert len(re.findall(r"[\d.]+ µs", rows[0])) == 2
