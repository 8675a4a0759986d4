"""``python -m phantom_ctrl.viz --log FILE.parquet (--html OUT.html | --live) [options]``.

Replays one logged run in Meshcat. The robot and the obstacles (``virtual_fixture``
disturbances) are rebuilt from the resolved config in the log's metadata unless
``--robot`` / ``--no-obstacle-from-config`` say otherwise. Bad input exits with status 2 and
one line on stderr, and leaves no partial HTML file.
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

from phantom_ctrl.errors import ConfigError, PhantomCtrlError

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line on stderr and exit status 2."""

    def error(self, message: str) -> Any:  # noqa: D102 (argparse override)
        print(f"error: {message}", file=sys.stderr)
        raise SystemExit(2)


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="python -m phantom_ctrl.viz", description=__doc__.split("\n")[0])
    p.add_argument("--log", required=True, help="Parquet log written by phantom_ctrl.sim")
    out = p.add_mutually_exclusive_group(required=True)
    out.add_argument("--html", help="write a self-contained HTML animation here")
    out.add_argument("--live", action="store_true", help="serve on 127.0.0.1 until Ctrl-C")
    p.add_argument(
        "--robot",
        default=None,
        help="phantom, an example-robot-data name (ur5, panda) or a URDF path "
        "(default: the robot of the log's config)",
    )
    p.add_argument(
        "--obstacle-from-config",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="draw the config's virtual fixtures (default: yes)",
    )
    p.add_argument("--downsample", type=int, default=1, help="keep every N-th log row")
    p.add_argument(
        "--force-scale",
        type=float,
        default=0.02,
        help="contact-force arrow length per newton [m/N]",
    )
    return p


def _config(meta: dict[str, Any]) -> Any:
    from phantom_ctrl.sim.config import parse_config

    if "config" not in meta:
        return None
    return parse_config(meta["config"])


def _robot(spec: str | None, cfg: Any) -> Any:
    from phantom_ctrl.model.loading import load_robot
    from phantom_ctrl.sim.build import load_robot_cfg

    if spec is not None:
        return load_robot(spec)
    if cfg is None:
        raise ConfigError("the log has no config in its metadata: pass --robot")
    return load_robot_cfg(cfg.robot)


def _obstacles(cfg: Any, robot: Any) -> list[Any]:
    from phantom_ctrl.disturbances import VirtualFixture
    from phantom_ctrl.sim.build_sources import build_disturbances

    if cfg is None:
        return []
    sources, _ = build_disturbances(cfg, robot, None)
    return [s for s in sources if isinstance(s, VirtualFixture)]


def run(args: argparse.Namespace) -> str:
    """Load the log, rebuild robot and obstacles, write the HTML or serve; return a message."""
    from phantom_ctrl.log import read_log
    from phantom_ctrl.viz.meshcat import show, write_html

    log = read_log(args.log)
    cfg = _config(log.metadata)
    robot = _robot(args.robot, cfg)
    obstacles = _obstacles(cfg, robot) if args.obstacle_from_config else []
    options = {"downsample": args.downsample, "force_scale": args.force_scale}
    if args.html is not None:
        path = write_html(log, robot, args.html, obstacles, **options)
        return f"wrote {path}"
    url = show(log, robot, obstacles, **options)
    print(f"serving {url} (Ctrl-C to stop)", flush=True)
    while True:
        time.sleep(3600)


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the process exit status."""
    from phantom_ctrl.sim.output import handle_sigterm

    args = _parser().parse_args(argv)
    try:
        with handle_sigterm():  # SIGTERM stops a live server as Ctrl-C does
            message = run(args)
    except (PhantomCtrlError, OSError, ValueError) as exc:
        lines = str(exc).strip().splitlines() or [type(exc).__name__]
        print(f"error: {lines[0]}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 0 if args.live else 130
    print(message)
    return 0
