"""The CLI: good runs write their outputs; every bad input is one line and status 2."""

from __future__ import annotations

import json
import subprocess
import sys
import warnings

import pytest
import yaml

from phantom_ctrl.commands.sim import main
from phantom_ctrl.io.log import read_log
from phantom_ctrl.io.output import MANIFEST

GOOD = {"sim": {"duration": 0.2}}
#: A joint torque that throws the PHANToM past its limits within the first 0.1 s [N·m].
THROW = {"type": "joint_torque", "torque": [50.0, 50.0, 50.0]}

# (config written to the file or raw text, extra CLI args, word the error line must name)
BAD = {
    "malformed_yaml": ("sim: {duration: 1\n", [], "malformed YAML"),
    "unknown_key": ({"sim": {"durration": 1}}, [], "sim.durration"),
    "wrong_type": ({"sim": {"duration": "fast"}}, [], "sim.duration"),
    "negative_duration": ({"sim": {"duration": -1}}, [], "sim.duration"),
    "missing_urdf": ({"robot": {"urdf": "/nonexistent.urdf"}, **GOOD}, [], "robot.urdf"),
    "unknown_trajectory": ({"trajectory": {"type": "spiral"}, **GOOD}, [], "trajectory"),
    "unknown_observer": ({"observers": ["nope"], **GOOD}, [], "observers[0]"),
    "bad_set_syntax": (GOOD, ["--set", "sim.duration"], "--set"),
    "diverging_run": ({"disturbances": [THROW], "sim": {"duration": 0.5}}, [], "diverged"),
    "diverging_compiled_run": ({"disturbances": [THROW], "sim": {"duration": 0.5},
                                "robot": {"name": "phantom", "backend": "analytic"}}, [],
                               "diverged"),
    "unstable_gains": ({"controller": {"stiffness": 1e7}, "sim": {"duration": 0.5}}, [],
                       "plant's step is unstable"),
    "compiled_engine_unsupported": (GOOD, ["--set", "sim.engine=compiled", "--set",
                                           "sim.integrator=rk4"], "semi-implicit Euler"),
    "unknown_engine": (GOOD, ["--set", "sim.engine=jit"], "sim.engine"),
    "unstable_explicit_ndob": ({"observers": [{"name": "ndob", "params": {"Y": 10.0}}], **GOOD},
                               ["--set", "sim.engine=numpy"], "explicit Euler is unstable"),
}


def write_config(folder, content) -> str:
    path = folder / "cfg.yaml"
    path.write_text(content if isinstance(content, str) else yaml.safe_dump(content))
    return str(path)


def assert_one_clean_line(err: str, word: str) -> None:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert word in lines[0] and lines[0].startswith("error: ")
    assert "Traceback" not in err


#: What a fresh interpreter's default filters print to stderr (everything but these).
SILENT = (DeprecationWarning, PendingDeprecationWarning, ImportWarning, ResourceWarning)


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_in_process_is_status_2_one_line_no_outputs(tmp_path, capsys, case):
    content, extra, word = BAD[case]
    out = tmp_path / "out"
    with warnings.catch_warnings(record=True) as caught:  # a process would print them
        warnings.simplefilter("always")
        status = main(["--config", write_config(tmp_path, content), "--out", str(out),
                       "--quiet", *extra])
    assert status == 2
    assert_one_clean_line(capsys.readouterr().err, word)
    assert [str(w.message) for w in caught if not issubclass(w.category, SILENT)] == []
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cfg.yaml"]  # no temp leftovers


# As a process (exit status, nothing else on stderr), one case per stage: the config, a run
# diverging in the NumPy engine, one in the compiled loop (its first load in the process); the
# in-process test above takes every case, with the warnings a process would print.
@pytest.mark.parametrize("case", ["unknown_key", "diverging_run", "diverging_compiled_run"])
def test_bad_input_as_a_subprocess(tmp_path, case):
    content, extra, word = BAD[case]
    out = tmp_path / "out"
    proc = subprocess.run(
        [sys.executable, "-m", "phantom_ctrl.sim", "--config", write_config(tmp_path, content),
         "--out", str(out), *extra],
        capture_output=True, text=True, timeout=120,
    )
    assert proc.returncode == 2
    assert_one_clean_line(proc.stderr, word)
    assert not out.exists()


def test_a_good_run_writes_config_log_and_metrics_with_units(tmp_path, capsys):
    out = tmp_path / "out"
    cfg = write_config(tmp_path, {"sim": {"duration": 5.0}})
    status = main(["--config", cfg, "--out", str(out), "--quiet", "--set", "sim.duration=0.3"])
    assert status == 0
    stdout = capsys.readouterr().out
    assert "mm" in stdout and "N·m" in stdout
    assert sorted(p.name for p in out.iterdir()) == sorted(
        [MANIFEST, "config.yaml", "log.parquet", "metrics.json"])
    resolved = yaml.safe_load((out / "config.yaml").read_text())
    assert resolved["sim"]["duration"] == 0.3  # --set overrides the file
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["duration_s"] == pytest.approx(0.3)
    assert metrics["tracking_rms_mm"][0] > 0
    log = read_log(out / "log.parquet")
    assert log.metadata["config"] == resolved
    assert len(log.t) == 30


def test_a_good_run_as_a_subprocess(tmp_path):
    out = tmp_path / "out"
    proc = subprocess.run(
        [sys.executable, "-m", "phantom_ctrl.sim", "--config", write_config(tmp_path, GOOD),
         "--out", str(out)],
        capture_output=True, text=True, timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""  # no progress bar when stderr is not a terminal
    assert "tracking RMS error" in proc.stdout and "mm" in proc.stdout
    assert (out / "log.parquet").is_file()
