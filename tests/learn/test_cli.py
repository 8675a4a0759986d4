"""``python -m phantom_ctrl.learn``: outputs on success; on error exit 2, one line, no output."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from phantom_ctrl.commands.learn import main
from phantom_ctrl.errors import ConfigError
from phantom_ctrl.learn.config import LearnCfg, load_learn_config
from phantom_ctrl.sim.config import load_config, parse_config
from phantom_ctrl.sim.run import simulate

CONFIG = Path("configs/learn_phantom.yaml")


@pytest.fixture(scope="module")
def csv_log(tmp_path_factory, logio):
    log = simulate(load_config("configs/exciting_quick.yaml", ["sim.log_every=1",
                                                                "sim.duration=1.5"]))
    path = tmp_path_factory.mktemp("cli") / "run.csv"
    return logio.write_csv(path, np.array(log.t), log["q"][:, 0], log["v"][:, 0],
                           log["tau_cmd"][:, 0])


def test_shipped_config_is_valid():
    cfg = load_learn_config(CONFIG)
    assert cfg.topic == "/joint_states" and cfg.dt == 1e-3
    assert [o.name for o in cfg.observer_list()] == ["ndob"]


def test_cli_writes_every_output(tmp_path, csv_log, capsys):
    out = tmp_path / "out"
    code = main(["--config", str(CONFIG), "--log", str(csv_log), "--out", str(out),
                 "--set", "model.max_epochs=20"])
    assert code == 0
    assert {"model.joblib", "dataset.parquet", "metrics.json"} <= {p.name for p in out.iterdir()}
    printed = capsys.readouterr().out
    assert "N·m" in printed and "1 gap" not in printed


def _fails(tmp_path, capsys, argv, message):
    out = tmp_path / "out"
    assert main(argv + ["--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and message in err and err.count("\n") == 1
    assert not out.exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".out")]  # no temp left


def test_bad_log_exits_2_without_outputs(tmp_path, csv_log, capsys):
    bad = tmp_path / "bad.csv"
    text = csv_log.read_text().splitlines()
    text[5], text[6] = text[6], text[5]  # time goes backwards
    bad.write_text("\n".join(text) + "\n")
    _fails(tmp_path, capsys, ["--config", str(CONFIG), "--log", str(csv_log), "--log", str(bad)],
           "not strictly increasing")


def test_unknown_config_key_exits_2(tmp_path, csv_log, capsys):
    raw = yaml.safe_load(CONFIG.read_text())
    raw["sim"] = {"dt": 0.001}
    path = tmp_path / "cfg.yaml"
    path.write_text(yaml.safe_dump(raw))
    _fails(tmp_path, capsys, ["--config", str(path), "--log", str(csv_log)], "sim: unknown key")


def test_wrong_control_period_is_one_error(tmp_path, csv_log, capsys):
    # a 1 kHz log read with dt = 0.1 ms: every interval is a gap, no usable segment
    _fails(tmp_path, capsys, ["--config", str(CONFIG), "--log", str(csv_log),
                              "--set", "dt=0.0001"], "no gap-free segment")


def test_module_entry_point(tmp_path):
    run = subprocess.run([sys.executable, "-m", "phantom_ctrl.learn", "--config", str(CONFIG),
                          "--log", str(tmp_path / "missing.csv"), "--out", str(tmp_path / "o")],
                         capture_output=True, text=True)
    assert run.returncode == 2
    assert run.stderr.strip().startswith("error: log not found") and "Traceback" not in run.stderr


@pytest.mark.parametrize("raw, message", [
    ({"topics": "/x"}, "topics: unknown key"),
    ({"model": {"hiden": 3}}, "model.hiden: unknown key"),
    ({"estimate": {"model_error": 2}}, "estimate.model_error"),
    ({"observers": []}, "observers"),
    ({"dt": -1e-3}, "dt"),
])
def test_config_is_strict(raw, message):
    with pytest.raises(ConfigError, match=message):
        parse_config(raw, LearnCfg)


def test_duplicate_observer_is_a_config_error(tmp_path, csv_log, capsys):
    _fails(tmp_path, capsys, ["--config", str(CONFIG), "--log", str(csv_log),
                              "--set", "observers=[ndob, ndob]"], "appear only once")
