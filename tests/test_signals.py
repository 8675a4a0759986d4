"""SIGTERM and SIGINT while outputs are being written, or while the live viewer serves.

The signal is sent at a known point (the child prints a line from inside the Parquet write,
or once it serves), never after a guessed delay. Afterwards the earlier output folder is
untouched, no temporary folder remains, and no Meshcat server is left listening.
"""

from __future__ import annotations

import json
import signal
import socket
import subprocess
import sys
import time
from urllib.parse import urlparse

import pytest
import yaml

from phantom_ctrl.io.output import MANIFEST

# Runs the sim CLI with a Parquet write that announces itself and then blocks.
CHILD = """
import sys, time
import phantom_ctrl.io.log as L
from phantom_ctrl.commands.sim import main

write = L.RunLog.to_parquet

def slow(self, path, b=0):
    write(self, path, b)
    print("writing", flush=True)
    time.sleep(120)

L.RunLog.to_parquet = slow
sys.exit(main(sys.argv[1:]))
"""


def wait_for(proc: subprocess.Popen, word: str) -> str:
    assert proc.stdout is not None
    for line in proc.stdout:
        if word in line:
            return line
    raise AssertionError(f"child exited before printing {word!r}: {proc.stderr.read()}")


@pytest.mark.parametrize("sig, status", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_during_the_parquet_write_leaves_the_earlier_output(tmp_path, sig, status):
    out = tmp_path / "out"
    out.mkdir()
    (out / MANIFEST).write_text(json.dumps({"tool": "phantom_ctrl", "kind": "run"}))
    (out / "log.parquet").write_text("earlier run")
    cfg = tmp_path / "cfg.yaml"
    cfg.write_text(yaml.safe_dump({"sim": {"duration": 0.1, "engine": "numpy"}}))
    proc = subprocess.Popen(
        [sys.executable, "-c", CHILD, "--config", str(cfg), "--out", str(out), "--quiet"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        wait_for(proc, "writing")
        assert len(list(tmp_path.glob(".out.tmp-*"))) == 1  # the run writes beside out
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == status
    assert err.strip().splitlines() == ["error: interrupted"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cfg.yaml", "out"]
    assert (out / "log.parquet").read_text() == "earlier run"
    assert sorted(p.name for p in out.iterdir()) == sorted([MANIFEST, "log.parquet"])


def _listening(port: int) -> bool:
    with socket.socket() as s:
        return s.connect_ex(("127.0.0.1", port)) == 0


def _closes(port: int, within_s: float = 20.0) -> bool:
    end = time.monotonic() + within_s
    while time.monotonic() < end:
        if not _listening(port):
            return True
        time.sleep(0.1)
    return False


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_the_live_viewer_leaves_no_server_behind(tmp_path, sig):
    pytest.importorskip("meshcat")
    from phantom_ctrl.commands.sim import main

    cfg = tmp_path / "cfg.yaml"
    cfg.write_text(yaml.safe_dump({"sim": {"duration": 0.1, "engine": "numpy"}}))
    assert main(["--config", str(cfg), "--out", str(tmp_path / "o"), "--quiet"]) == 0
    proc = subprocess.Popen(
        [sys.executable, "-m", "phantom_ctrl.viz", "--log", str(tmp_path / "o" / "log.parquet"),
         "--live"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        url = wait_for(proc, "serving").split()[1]
        port = urlparse(url).port
        assert port is not None and _listening(port)
        proc.send_signal(sig)
        proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == (0 if sig == signal.SIGTERM else -signal.SIGKILL)
    assert _closes(port), f"a Meshcat server still listens on port {port}"
