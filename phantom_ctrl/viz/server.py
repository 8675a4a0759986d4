"""MeshcatServer: a local Meshcat server bound to the loopback interface only.

meshcat's own server binds its ZeroMQ socket to 127.0.0.1 but its web server (tornado
``Application.listen(port)``) to every interface. This module runs the same bridge with a
web application that listens on 127.0.0.1, in a subprocess
(``python -m phantom_ctrl.viz.server``), and connects a ``meshcat.Visualizer`` to it.
"""

from __future__ import annotations

import atexit
import os
import subprocess
import sys
import threading
import weakref
from typing import Any

from phantom_ctrl.errors import PhantomCtrlError

__all__ = ["MeshcatServer", "LOOPBACK"]

LOOPBACK = "127.0.0.1"


class MeshcatServer:
    """A Meshcat server subprocess on 127.0.0.1 and a Visualizer connected to it.

    The process is stopped by :meth:`close`, on leaving a ``with`` block, when the
    interpreter exits, and (unless ``persistent``) when the object is garbage-collected; it
    also exits by itself when this process dies by a signal (its stdin pipe closes).

    Args:
        persistent: Keep serving after this object is collected (until the interpreter
            exits), so a returned URL stays valid.

    Raises:
        PhantomCtrlError: If the server process does not start.
    """

    def __init__(self, persistent: bool = False):
        args = [sys.executable, "-u", "-m", "phantom_ctrl.viz.server"]
        # stdin is the lifeline: the server exits when this process dies (even by SIGKILL)
        self._proc = subprocess.Popen(
            args, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
            start_new_session=True,
        )
        atexit.register(_stop, self._proc)
        if not persistent:
            weakref.finalize(self, _stop, self._proc)
        self.zmq_url, self.web_url = self._read_urls()
        from meshcat.visualizer import ViewerWindow, Visualizer

        self.visualizer: Any = Visualizer(
            window=ViewerWindow(self.zmq_url, start_server=False, server_args=[])
        )

    def _read_urls(self) -> tuple[str, str]:
        urls: dict[str, str] = {}
        assert self._proc.stdout is not None
        while len(urls) < 2:
            line = self._proc.stdout.readline().decode("utf-8").strip()
            if not line and self._proc.poll() is not None:
                stderr = self._proc.stderr
                err = stderr.read().decode("utf-8", "replace") if stderr is not None else ""
                self.close()
                last = err.strip().splitlines()[-1:] or ["no output"]
                raise PhantomCtrlError(f"meshcat server exited at start: {last[0]}")
            key, sep, value = line.partition("=")
            if sep and key in ("zmq_url", "web_url"):
                urls[key] = value
        return urls["zmq_url"], urls["web_url"]

    @property
    def pid(self) -> int:
        """Process id of the server."""
        return int(self._proc.pid)

    def close(self) -> None:
        """Stop the server process (idempotent)."""
        _stop(self._proc)

    def __enter__(self) -> MeshcatServer:
        """Enter a ``with`` block."""
        return self

    def __exit__(self, *exc: object) -> None:
        """Stop the server on leaving the ``with`` block."""
        self.close()


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def _exit_with_parent() -> None:
    """Block until stdin closes (the parent exited, however it died), then exit at once."""
    try:
        while sys.stdin.buffer.read(4096):
            pass
    finally:
        os._exit(0)


def _serve() -> None:
    """Run the bridge in this process, web server and ZeroMQ on 127.0.0.1 (blocks)."""
    import tornado.web
    from meshcat.servers import zmqserver as zs

    class LoopbackApplication(tornado.web.Application):
        def listen(self, port: int, address: str | None = None, **kwargs: Any) -> Any:  # type: ignore[override]
            return super().listen(port, address=LOOPBACK, **kwargs)

    class LoopbackBridge(zs.ZMQWebSocketBridge):
        def make_app(self) -> tornado.web.Application:
            static = {"path": zs.VIEWER_ROOT, "default_filename": zs.VIEWER_HTML}
            return LoopbackApplication(
                [
                    (r"/static/(.*)", zs.StaticFileHandlerNoCache, static),
                    (r"/", zs.WebSocketHandler, {"bridge": self}),
                ]
            )

    threading.Thread(target=_exit_with_parent, daemon=True).start()
    bridge = LoopbackBridge(host=LOOPBACK)
    print(f"zmq_url={bridge.zmq_url}")
    print(f"web_url={bridge.web_url}")
    bridge.run()


if __name__ == "__main__":
    _serve()
