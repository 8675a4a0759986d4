"""``python -m phantom_ctrl.viz --log FILE.parquet [--log B.parquet] (--html OUT | --live)``.

Replays a logged run in Meshcat. The robot and the obstacles (``virtual_fixture``
disturbances) are rebuilt from the resolved config in the log's metadata unless
``--robot`` / ``--no-obstacle-from-config`` say otherwise. Two or more ``--log`` with
``--html`` write one page with the runs side by side (same camera, same force scale, time in
sync), e.g. the NDOB and fNN conditions of Fig. 7. Bad input exits with status 2 and one line
on stderr, and leaves no partial HTML file.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

from phantom_ctrl.commands import errors as cli_errors
from phantom_ctrl.errors import ConfigError

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line on stderr and exit status 2."""

    def error(self, message: str) -> Any:  # noqa: D102 (argparse override)
        raise SystemExit(cli_errors.error(message))


def _parser(prog: str | None = None) -> argparse.ArgumentParser:
    p = _Parser(prog=prog or "python -m phantom_ctrl.viz",
                description="Replay a logged run in Meshcat: a self-contained HTML page or a "
                "live viewer; two or more logs side by side.")
    p.add_argument("--log", required=True, action="append",
                   help="Parquet log written by phantom_ctrl.sim (twice: side by side)")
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
        default=None,
        help="fixed contact-force arrow length per newton [m/N], to compare pages "
        "(default: the largest |F| draws an arrow half the path extent long)",
    )
    p.add_argument("--at-time", type=float, default=None,
                   help="open the page paused at this log time [s]")
    p.add_argument("--frame", choices=("arm", "motion"), default="arm",
                   help="frame the camera on the whole arm and the obstacles (default) or "
                   "close up on the motion")
    p.add_argument("--loop", action="store_true",
                   help="play the HTML page in a loop (default: stop on the last frame)")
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


def _label(log: Any, path: str) -> str:
    """The pane's title: the file name and what the run compensated."""
    from pathlib import Path

    comp = log.metadata.get("config", {}).get("compensation") or {}
    what = {"observer": f"{str(comp.get('observer', '')).upper()} compensation (lumped)",
            "learned": "learned compensation (internal only)",
            "none": "no compensation"}.get(str(comp.get("source")), "")
    return f"{Path(path).stem}: {what}" if what else Path(path).stem


def run(args: argparse.Namespace) -> str:
    """Load the logs, rebuild robots and obstacles, write the HTML or serve; return a message."""
    from phantom_ctrl.io.log import read_log
    from phantom_ctrl.viz.meshcat import Panel, show, write_comparison

    if args.live and len(args.log) > 1:
        raise ConfigError("--live shows one log; use --html for logs side by side")
    panels = []
    for path in args.log:
        log = read_log(path)
        cfg = _config(log.metadata)
        robot = _robot(args.robot, cfg)
        obstacles = _obstacles(cfg, robot) if args.obstacle_from_config else []
        panels.append(Panel(_label(log, path), log, robot, obstacles))
    options = {"downsample": args.downsample, "force_scale": args.force_scale,
               "frame": args.frame}
    if args.html is not None:
        path = write_comparison(panels, args.html, at_time=args.at_time, loop=args.loop,
                                **options)
        return f"wrote {path}"
    url = show(panels[0].log, panels[0].robot, panels[0].obstacle, **options)
    print(f"serving {url} (Ctrl-C to stop)", flush=True)
    while True:
        time.sleep(3600)


def main(argv: list[str] | None = None, prog: str | None = None) -> int:
    """Entry point; returns the process exit status (``prog``: the name in the usage line)."""
    from phantom_ctrl.io.output import handle_sigterm

    args = _parser(prog).parse_args(argv)

    def body() -> int:
        with handle_sigterm():  # SIGTERM stops a live server as Ctrl-C does
            message = run(args)
        print(message)
        return 0

    first = cli_errors.first_line
    return cli_errors.run_guarded(body, describe=first, also={OSError: first, ValueError: first},
                                  on_interrupt=cli_errors.interrupted(None, 0 if args.live
                                                                      else 130))
