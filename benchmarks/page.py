"""Run the benchmarks the documentation quotes and write docs/benchmarks.md from their output.

    python benchmarks/page.py [--only NAME ...] [--list] [--render]

Each benchmark is a command of the documentation or a script of ``benchmarks/``, run in a
new process from an empty folder. Every run is appended to ``benchmarks/results.json`` with
the machine, the date, the commit (``+``: with uncommitted changes), the load average before
and after, the wall time, the printed output and the figures read from it; the page shows
each figure as the range over the recorded runs (each run's date and load beside it) and the
latest output. ``--only`` runs some benchmarks and keeps the others' records; ``--render``
only rewrites the page. The documentation quotes the page's ranges; a run with the machine's
1-minute load average above half its cores is marked "under load".
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
RESULTS = HERE / "results.json"
PAGE = ROOT / "docs" / "benchmarks.md"
KEEP = 8  # records kept per benchmark
# a figure is one value, or the [lowest, highest] of the rounds within one run
Figures = Callable[[str, float, Path], dict[str, Any]]


def _number(pattern: str, text: str, group: int = 1) -> float | None:
    m = re.search(pattern, text, flags=re.M)
    return None if m is None else float(m.group(group))


def _size_mb(path: Path) -> float:
    return path.stat().st_size / 1e6


def _wall(label: str) -> Figures:
    return lambda out, wall, folder: {label: wall}


def _main_job(out: str, wall: float, folder: Path) -> dict[str, Any]:
    fig: dict[str, Any] = {"wall time [s]": wall}
    train = _number(r"^trained .* in ([\d.]+) s$", out)
    if train is not None:
        fig["training [s]"] = train
    data = folder / "o" / "dataset_train.parquet"
    if data.is_file():
        fig["dataset_train.parquet [MB]"] = _size_mb(data)
    return fig


def _estimator(out: str, wall: float, folder: Path) -> dict[str, Any]:
    fig: dict[str, Any] = {}
    case = ""
    for line in out.splitlines():
        m = re.match(r"^(\S+): build and first update ([\d.]+) s", line)
        if m:
            case = m.group(1)
            fig[f"{case}: build and first update [s]"] = float(m.group(2))
        m = re.match(r"^\s+(\S+\(.*?\))\s+([\d.]+)–([\d.]+) µs per call", line)
        if m and case:  # the fastest and the slowest round
            fig[f"{case}: {m.group(1)} [µs per call]"] = [float(m.group(2)), float(m.group(3))]
    return fig


def _online(out: str, wall: float, folder: Path) -> dict[str, Any]:
    fig: dict[str, Any] = {}
    for label, pattern in (
            ("first build with the network [s]", r"estimator built in ([\d.]+) s"),
            ("estimator cost per call, p50 [µs]", r"estimator cost per call \[µs\]: p50 ([\d.]+)"),
            ("estimator cost per call, p99 [µs]", r"estimator cost per call .*p99 ([\d.]+)"),
            ("loop jitter, p99 [µs]", r"^jitter .*p99 ([\d.]+)")):
        value = _number(pattern, out)
        if value is not None:
            fig[label] = value
    return fig


def _robots(out: str, wall: float, folder: Path) -> dict[str, Any]:
    fig: dict[str, Any] = {}
    for line in out.splitlines():
        m = re.match(r"^(phantom|ur5|panda)\s+(one [\d.]+ s run|the same loop hand-written|"
                     r"\d+ exciting runs)\S*.*?\s([\d.]+)\s+([\d.]+)×", line)
        if m:
            case = {"one": "one run", "the": "hand-written on Pinocchio"}.get(
                m.group(2).split()[0], "batch, per run")
            fig[f"{m.group(1)}, {case} [µs per period]"] = float(m.group(3))
    return fig


def _sample(out: str, wall: float, folder: Path) -> dict[str, Any]:
    fig: dict[str, Any] = {"wall time [s]": wall}
    for name in ("phantom_sample.csv", "phantom_sample_bag"):
        value = _number(rf"^{name}: .*?(\d+) kB$", out)
        if value is not None:
            fig[f"{name} [kB]"] = value
    return fig


@dataclass(frozen=True)
class Bench:
    """One benchmark: the command (``{out}``: its output folder) and how to read it."""

    title: str
    command: str
    figures: Figures
    fresh_cache: bool = False  # an empty Numba cache: the first run of an install
    needs: tuple[str, ...] = field(default_factory=tuple)  # commands run first, not timed


LEARN = ("phantom-ctrl learn --config learn_phantom --log phantom_sample.csv --log "
         "phantom_sample_bag --out learned --quiet")
BENCHES = {
    "main_job_first": Bench(
        "The main job, first run of an install (empty compile cache)",
        "phantom-ctrl sim --config framework --out o --quiet", _main_job, fresh_cache=True),
    "main_job": Bench(
        "The main job (compiled steps cached)",
        "phantom-ctrl sim --config framework --out o --quiet", _main_job),
    "reproduce_quick": Bench(
        "Every figure, quick form", "phantom-ctrl reproduce --quick --out o --quiet",
        _wall("wall time [s]")),
    "figure_eight_quick": Bench(
        "A 2 s figure-eight run (a new process, compiled steps cached)",
        "phantom-ctrl sim --config figure_eight_quick --out o --quiet", _wall("wall time [s]")),
    "sample_log": Bench(
        "Writing the sample logs", "phantom-ctrl sim --config sample_log --out o --quiet",
        _sample),
    "learn_sample": Bench(
        "Learning from the sample logs (a new process)", LEARN, _wall("wall time [s]")),
    "estimator": Bench(
        "The online estimator: first build and cost per call (the first build compiles the "
        "step, or loads it from Numba's cache when an earlier process compiled it)",
        f"python {HERE / 'bench_estimator.py'} --calls 5000 --rounds 5", _estimator),
    "estimator_first": Bench(
        "The online estimator with the network, first build of an install (empty compile "
        "cache)",
        f"python {HERE / 'bench_estimator.py'} --cases phantom+network --calls 2000 --rounds 3",
        _estimator, fresh_cache=True),
    "online_estimator": Bench(
        "The estimator at 1 kHz beside a simulated device, with the sample logs' network "
        "(examples/online_estimator.py)",
        f"python {ROOT / 'examples' / 'online_estimator.py'} --model learned --seconds 3",
        _online, needs=(LEARN,)),
    "robots": Bench(
        "The compiled loop per control period, three robots (short runs)",
        f"python {HERE / 'bench_robots.py'} --duration 2 --batch-s 1 --runs 8 --repeats 2",
        _robots),
}


def machine() -> dict[str, object]:
    """What the figures were measured on."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import numba
    import numpy

    return {"cpu": cpu, "cores": os.cpu_count(), "system": platform.platform(terse=True),
            "python": platform.python_version(), "numpy": numpy.__version__,
            "numba": numba.__version__}


def commit() -> str:
    """The checkout's commit, ``+`` when it has uncommitted changes ('' outside a checkout)."""
    def git(*args: str) -> str:
        proc = subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True)
        return proc.stdout.strip() if proc.returncode == 0 else ""

    head = git("rev-parse", "--short", "HEAD")
    return head + ("+" if head and git("status", "--porcelain", "--untracked-files=no") else "")


def run(name: str) -> dict[str, object]:
    """Run one benchmark in an empty folder; its record."""
    bench = BENCHES[name]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT),
                                                       os.environ.get("PYTHONPATH", "")]))
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        if bench.fresh_cache:
            env["NUMBA_CACHE_DIR"] = str(folder / "numba-cache")
        for command in bench.needs:
            subprocess.run(command, shell=True, cwd=folder, env=env, check=True,
                           capture_output=True)
        load_before = os.getloadavg()[0]
        t0 = time.perf_counter()
        proc = subprocess.run(bench.command, shell=True, cwd=folder, env=env, text=True,
                              capture_output=True)
        wall = time.perf_counter() - t0
        load_after = os.getloadavg()[0]
        if proc.returncode:
            raise SystemExit(f"{name}: {bench.command!r} failed:\n{proc.stderr[-2000:]}")
        figures = bench.figures(proc.stdout, wall, folder)
    shown = bench.command.replace(str(ROOT) + os.sep, "")
    return {"name": name, "command": shown, "date": datetime.now(timezone.utc).isoformat(
        timespec="minutes"), "commit": commit(), "machine": machine(),
        "load": [load_before, load_after],
        "wall_s": wall, "figures": figures, "output": proc.stdout.strip()}


def _range(values: list[float | list[float]]) -> str:
    flat = [x for v in values for x in (v if isinstance(v, list) else [v])]
    lo, hi = min(flat), max(flat)
    digits = 0 if hi >= 100 else 1 if hi >= 1 else 2
    if f"{lo:.{digits}f}" == f"{hi:.{digits}f}":
        return f"{lo:.{digits}f}"
    return f"{lo:.{digits}f}–{hi:.{digits}f}"


def _loaded(record: dict) -> bool:
    cores = int(record["machine"]["cores"] or 1)
    return max(record["load"]) > 0.5 * cores


def _when(record: dict) -> str:
    load = " / ".join(f"{x:.1f}" for x in record["load"])
    code = f", code {record['commit']}" if record.get("commit") else ""
    return f"{record['date'][:16].replace('T', ' ')} UTC{code}, load {load}" + (
        " (under load)" if _loaded(record) else "")


def render(results: dict[str, list[dict]]) -> str:
    """The page: per benchmark its command, the figures' ranges and the latest output."""
    lines = ["# Benchmarks", "",
             "Generated by `python benchmarks/page.py` from the output of the commands below "
             "(records in `benchmarks/results.json`); do not edit it by hand. Each command ran "
             "in a new process from an empty folder. A figure is the range over the recorded "
             "runs; the load is the machine's 1-minute load average before / after the run, "
             "and a run is marked *under load* when it exceeded half the cores (the machine "
             "is shared: such figures are upper bounds).", ""]
    machines = {json.dumps(r["machine"], sort_keys=True) for rs in results.values() for r in rs}
    for m in sorted(machines):
        d = json.loads(m)
        lines.append(f"- Machine: {d['cpu']}, {d['cores']} cores, {d['system']}, Python "
                     f"{d['python']}, NumPy {d['numpy']}, Numba {d['numba']}.")
    for name, bench in BENCHES.items():
        records = results.get(name, [])
        lines += ["", f"## {bench.title}", ""]
        if not records:
            lines += [f"Not recorded yet: `python benchmarks/page.py --only {name}`."]
            continue
        lines += [f"`{records[-1]['command']}`" + (
            " on an empty Numba cache (`NUMBA_CACHE_DIR` a new folder)" if bench.fresh_cache
            else ""), "", "| figure | measured | runs |", "|---|---|---|"]
        labels = list(dict.fromkeys(k for r in records for k in r["figures"]))
        for label in labels:
            values = [r["figures"][label] for r in records if label in r["figures"]]
            lines.append(f"| {label} | {_range(values)} | {len(values)} |")
        if any(isinstance(v, list) for r in records for v in r["figures"].values()):
            lines += ["", "(A cost per call is the range over the timed rounds of every run.)"]
        lines += ["", "Runs: " + "; ".join(_when(r) for r in records) + ".", "",
                  "Latest output:", "", "```text", records[-1]["output"] or "(none)", "```"]
    return "\n".join(lines) + "\n"


def main() -> None:
    """Run the chosen benchmarks, record them, rewrite the page."""
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--only", nargs="+", choices=list(BENCHES), default=None)
    p.add_argument("--list", action="store_true", help="list the benchmarks and exit")
    p.add_argument("--render", action="store_true", help="only rewrite the page")
    args = p.parse_args()
    if args.list:
        for name, bench in BENCHES.items():
            print(f"{name:20s} {bench.command.replace(str(ROOT) + os.sep, '')}")
        return
    if shutil.which("phantom-ctrl") is None:
        raise SystemExit("phantom-ctrl is not on PATH: pip install -e . first")
    results = json.loads(RESULTS.read_text()) if RESULTS.is_file() else {}
    for name in [] if args.render else (args.only or list(BENCHES)):
        print(f"{name}: {BENCHES[name].command}", file=sys.stderr, flush=True)
        record = run(name)
        print(f"  {record['wall_s']:.1f} s", file=sys.stderr, flush=True)
        results[name] = (results.get(name, []) + [record])[-KEEP:]
        RESULTS.write_text(json.dumps(results, indent=1, ensure_ascii=False) + "\n")
    PAGE.write_text(render(results))


if __name__ == "__main__":
    main()
