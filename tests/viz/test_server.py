"""The live server listens on the loopback interface only and serves the replay."""

import sys
import urllib.request
from pathlib import Path

import pytest

from phantom_ctrl.viz.meshcat import show
from phantom_ctrl.viz.server import MeshcatServer


def _listening_addresses(port):
    """Local IPv4/IPv6 addresses (hex, as in /proc/net/tcp*) listening on ``port``."""
    found = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            address, _, hex_port = local.partition(":")
            if state == "0A" and int(hex_port, 16) == port:
                found.append(address)
    return found


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/net/tcp")
def test_live_server_binds_loopback_and_serves_the_scene(runs):
    log, robot, obstacle = runs["phantom"]
    with MeshcatServer() as server:
        url = show(log, robot, obstacle, server=server, downsample=10)
        assert url.startswith("http://127.0.0.1:") and url == server.web_url
        web_port = int(url.split(":")[2].split("/")[0])
        zmq_port = int(server.zmq_url.rsplit(":", 1)[1])
        for port in (web_port, zmq_port):
            assert _listening_addresses(port) == ["0100007F"]  # 127.0.0.1, nothing else
        direct = urllib.request.build_opener(urllib.request.ProxyHandler({}))  # no proxy
        with direct.open(url, timeout=10) as response:
            assert response.status == 200 and b"meshcat" in response.read().lower()
        proc = server._proc
    assert proc.poll() is not None  # stopped on leaving the block
