import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from phantom_ctrl.commands.identify import main
from phantom_ctrl.model.identified import load_identified
from phantom_ctrl.resources import config_dir

REPO = Path(__file__).resolve().parents[2]
QUICK = {
    "robot": "phantom",
    "regressor": {"smooth_velocity": 0.01},
    "excitation": {"n_random": 4, "n_restarts": 1, "maxiter": 3},
    "data": {
        "source": "simulate",
        "duration": 5.0,
        "rate": 200.0,
        "friction": {
            "Fc": [0.0049, 0.0031, 0.001],
            "Fv": [0.06, 0.048, 0.032],
            "smooth_velocity": 0.01,
        },
    },
    "estimation": {"stribeck": True},
    "output": "quick.yaml",
}


def _write(tmp_path, cfg):
    path = tmp_path / "cfg.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def test_cli_prints_the_table_and_writes_a_loadable_file(tmp_path, capsys, phantom):
    out = tmp_path / "out"
    assert main(["--config", str(_write(tmp_path, QUICK)), "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "error %" in text and "kg·m²" in text and "base parameters: 14 (8 inertial)" in text
    # noise-free data (weights 1/σ̂ ~ 1e10): the SDP still solves and is consistent
    assert "standard parameters physically consistent: True" in text
    model = load_identified(out / "quick.yaml", phantom)
    assert model.nv == 3
    doc = yaml.safe_load((out / "quick.yaml").read_text())
    assert doc["friction"]["stribeck"] is not None


@pytest.mark.parametrize(
    "patch, message",
    [({"bogus": 1}, "bogus: unknown key"), ({"data": {"source": "log", "path": "/no/file"}}, "")],
)
def test_cli_errors_are_one_line_exit_2_no_output(tmp_path, capsys, patch, message):
    out = tmp_path / "out"
    assert main(["--config", str(_write(tmp_path, dict(QUICK, **patch))), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error:")
    assert message in err and "Traceback" not in err
    assert not out.exists()


def test_module_entry_point_exits_2_with_one_error_line(tmp_path):
    """``python -m identification`` as a process: main()'s status and one stderr line."""
    out = tmp_path / "out"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "identification",
            "--config",
            str(_write(tmp_path, dict(QUICK, bogus=1))),
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        cwd=REPO,
    )
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and proc.stderr.startswith("error:")
    assert "bogus: unknown key" in proc.stderr and "Traceback" not in proc.stderr
    assert not out.exists()


def test_shipped_config_is_valid():
    from identification import load_identification_config

    cfg = load_identification_config(config_dir() / "identification_phantom.yaml")
    assert cfg.data.source == "simulate" and cfg.excitation is not None
