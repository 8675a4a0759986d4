"""Meshcat replay of a RunLog: the robot, the obstacle, the paths and the contact force.

One run of a log becomes a ``meshcat.animation.Animation`` with one frame per (downsampled)
log row, at the log rate. Task-frame signals (x, x_des, F_contact) and the obstacle are
mapped to the world with the robot's task pose, ``x_world = R x + p``. Two ways to view it:

* :func:`show` draws into a live server on 127.0.0.1 and returns its URL;
* :func:`write_html` writes a self-contained HTML page (no server, no network), and
  :func:`write_comparison` one with two or more runs side by side (same camera, same force
  scale, time in sync), e.g. NDOB | fNN of Fig. 7.
"""

from __future__ import annotations

import os
import uuid
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from phantom_ctrl.disturbances.virtual_fixture import FixtureRegion, VirtualFixture
from phantom_ctrl.errors import PhantomCtrlError, ShapeError
from phantom_ctrl.log import RunLog
from phantom_ctrl.model.coupling import CoordinateMap
from phantom_ctrl.model.robot import RobotModel
from phantom_ctrl.viz.robot_visuals import RobotVisuals
from phantom_ctrl.viz.scene import (
    DESIRED_POINT,
    FORCE_PATH,
    OBSTACLE_PATH,
    PATH_ACTUAL,
    PATH_DESIRED,
    View,
    arrow_frames,
    away_from_arm,
    draw_arrow,
    draw_obstacles,
    draw_paths,
    frame_view,
    pose,
    set_camera,
)

__all__ = [
    "comparison_page",
    "frame_panels",
    "html_page",
    "Panel",
    "write_comparison",
    "DESIRED_POINT",
    "notebook_view",
    "Replay",
    "replay",
    "show",
    "write_html",
    "OBSTACLE_PATH",
    "PATH_DESIRED",
    "PATH_ACTUAL",
    "FORCE_PATH",
]

Obstacles = VirtualFixture | FixtureRegion | Sequence[VirtualFixture | FixtureRegion] | None
_TINY = 1e-6  # scale of a zero-length part (an exactly singular matrix upsets three.js)


@dataclass(frozen=True)
class Replay:
    """What :func:`replay` drew and animated.

    Attributes:
        t: Time of each animation frame, shape (K',) [s].
        q_tree: Pinocchio configuration of each frame, shape (K', nq).
        fps: Animation frame rate [1/s] (the log rate over ``downsample``).
        animation: The ``meshcat.animation.Animation`` sent to the viewer.
        visual_nodes: Meshcat path of each robot visual (carries its world placement).
        view: The camera, drawn sizes and force scale used.
        force_N: |F_contact| at each frame [N] (zeros if the log has no contact force).
        arrow_length: Drawn force-arrow length at each frame [m].
    """

    t: np.ndarray
    q_tree: np.ndarray
    fps: float
    animation: Any
    visual_nodes: tuple[str, ...]
    view: View
    force_N: np.ndarray
    arrow_length: np.ndarray


@dataclass(frozen=True)
class Panel:
    """One run of a side-by-side page: a label, the log, its robot and obstacles."""

    label: str
    log: RunLog
    robot: RobotModel
    obstacle: Obstacles = None


@dataclass(frozen=True)
class _Signals:
    """World-frame signals of the kept rows of one run."""

    rows: np.ndarray
    theta: np.ndarray
    x: np.ndarray  # (K', 3) [m]
    x_des: np.ndarray | None  # (K', 3) [m]
    F: np.ndarray  # (K', 3) [N], zeros without F_contact
    away: np.ndarray  # direction off the arm at the start (camera side) [-]


def _regions(obstacle: Obstacles) -> list[FixtureRegion]:
    """The obstacle regions (task frame) of None, one obstacle or a sequence of them."""
    if obstacle is None:
        return []
    items = [obstacle] if isinstance(obstacle, (VirtualFixture, FixtureRegion)) else obstacle
    out = []
    for item in items:
        if isinstance(item, VirtualFixture):
            item = item.region()
        if not isinstance(item, FixtureRegion):
            raise PhantomCtrlError(f"obstacle must be a VirtualFixture or FixtureRegion: {item!r}")
        out.append(item)
    return out


def _rows(log: RunLog, b: int, downsample: int) -> np.ndarray:
    if not isinstance(downsample, int) or downsample < 1:
        raise ShapeError(f"downsample must be an integer >= 1, got {downsample!r}")
    if not 0 <= b < log.n_runs:
        raise ShapeError(f"run b={b} out of range: the log has {log.n_runs} run(s)")
    if log.t.shape[0] < 1:
        raise ShapeError("the log has no samples")
    return np.arange(0, log.t.shape[0], downsample)


def _signals(log: RunLog, robot: RobotModel, b: int, downsample: int) -> _Signals:
    rows = _rows(log, b, downsample)
    theta = np.asarray(log["q"][rows, b], dtype=float)
    if theta.shape[1] != robot.nv:
        raise ShapeError(f"log q has {theta.shape[1]} coordinates, robot {robot.name} {robot.nv}")
    R, p = robot.task_pose
    x_task = np.asarray(log["x"][rows, b]) if "x" in log.signals else robot.fk(theta)
    x_des = np.asarray(log["x_des"][rows, b]) @ R.T + p if "x_des" in log.signals else None
    F = np.asarray(log["F_contact"][rows, b]) @ R.T if "F_contact" in log.signals else None
    model = robot.pin_model
    data = model.createData()
    pin.forwardKinematics(model, data, CoordinateMap(model, robot.G).config(theta[:1])[0])
    x = x_task @ R.T + p
    last = model.frames[model.getFrameId(robot.ee_frame)].parentJoint
    away = away_from_arm(x[0], data.oMi[min(1, model.njoints - 1)].translation,
                         data.oMi[last].translation)
    return _Signals(rows, theta, x, x_des, np.zeros((rows.size, 3)) if F is None else F, away)


def frame_panels(
    panels: Sequence[Panel], b: int = 0, downsample: int = 1, force_scale: float | None = None
) -> View:
    """One view for every panel: framed on all their paths, one force scale for all."""
    sig = [_signals(pn.log, pn.robot, b, downsample) for pn in panels]
    paths = [s.x for s in sig] + [s.x_des for s in sig if s.x_des is not None]
    F_max = max(float(np.linalg.norm(s.F, axis=1).max()) for s in sig)
    return frame_view(paths, F_max, sig[0].away, force_scale)


def _animate(vis: Any, visuals: RobotVisuals, q_tree: np.ndarray, sig: _Signals,
             arrows: list, fps: float) -> Any:
    """One animation frame per configuration: visuals, desired point and the force arrow."""
    from meshcat.animation import Animation

    anim = Animation(default_framerate=fps)
    for k, qc in enumerate(q_tree):
        with anim.at_frame(vis, k) as frame:
            for i, M in enumerate(visuals.placements(qc)):
                frame[visuals.node(i)].set_transform(M)
            if sig.x_des is not None:
                frame[DESIRED_POINT].set_transform(pose(np.eye(3), sig.x_des[k]))
            a = arrows[k]
            frame[FORCE_PATH].set_transform(a["base"])
            frame[f"{FORCE_PATH}/shaft"].set_transform(a["shaft_T"])
            frame[f"{FORCE_PATH}/shaft"].set_property("scale", "vector3", a["shaft_scale"].tolist())
            frame[f"{FORCE_PATH}/head"].set_transform(a["head_T"])
            frame[f"{FORCE_PATH}/head"].set_property("scale", "vector3", a["head_scale"].tolist())
    return anim


def replay(
    vis: Any,
    log: RunLog,
    robot: RobotModel,
    obstacle: Obstacles = None,
    b: int = 0,
    downsample: int = 1,
    force_scale: float | None = None,
    view: View | None = None,
    robot_opacity: float = 0.6,
    play: bool = True,
) -> Replay:
    """Draw run ``b`` of a log into a Meshcat visualizer and set its animation.

    The camera is framed on the task-space motion (see :func:`~phantom_ctrl.viz.scene.frame_view`);
    the paths are tubes, the obstacle a translucent volume on its side of the boundary, the
    moving desired point a sphere and the contact force an arrow from the end effector's
    sphere. Meshcat's grid and axes (at the world origin) are hidden.

    Args:
        vis: A ``meshcat.Visualizer`` (live, or a :class:`SceneRecorder`'s).
        log: The log; needs signal ``q`` (K, B, n) [rad]; ``x``, ``x_des`` (K, B, 3) [m] and
            ``F_contact`` (K, B, 3) [N] (task frame) are drawn when present.
        robot: The robot that produced the log (its URDF visuals are drawn).
        obstacle: The virtual fixture(s) or region(s) (task frame) to draw, or None; the
            i-th is drawn at ``obstacle/<i>``.
        b: Which run of the log.
        downsample: Keep every ``downsample``-th log row; one animation frame per kept row.
        force_scale: Fixed arrow length per newton [m/N] to compare pages; None: the log's
            largest |F| draws an arrow half the path extent long.
        view: A view shared with other panes (camera, sizes, force scale); overrides
            ``force_scale``.
        robot_opacity: Opacity of the robot's links, so the paths show through them.
        play: Start playing the animation when the viewer opens.

    Returns:
        The frame times, configurations, animation, view and arrow lengths.

    Raises:
        ShapeError: On a bad ``b``, ``downsample`` or ``force_scale``, or a log whose q does
            not fit the robot.
        ModelError: If the robot's visuals cannot be built.
    """
    sig = _signals(log, robot, b, downsample)
    if view is None:
        view = frame_panels([Panel("", log, robot)], b, downsample, force_scale)
    visuals = RobotVisuals(robot)
    visuals.draw(vis, opacity=robot_opacity)
    q_tree = visuals.tree_configurations(sig.theta)
    draw_paths(vis, sig.x, sig.x_des, view)
    draw_obstacles(vis, _regions(obstacle), robot.task_pose, view)
    draw_arrow(vis, view)
    arrows = arrow_frames(sig.F, sig.x, view, visuals.sphere_radius_at(q_tree[0], sig.x[0]))
    t = np.asarray(log.t[sig.rows], dtype=float)
    fps = 1.0 / float(np.median(np.diff(t))) if t.size > 1 else 1.0
    anim = _animate(vis, visuals, q_tree, sig, arrows, fps)
    set_camera(vis, view)
    vis.set_animation(anim, play=play, repetitions=1)
    nodes = tuple(visuals.node(i) for i in range(len(visuals.names)))
    return Replay(t, q_tree, fps, anim, nodes, view, np.linalg.norm(sig.F, axis=1),
                  np.array([float(a["length"]) for a in arrows]))


def _write_atomic(path: Path, text: str) -> Path:
    """Write ``text`` via a temporary file in the same folder, then rename: never partial."""
    if not path.parent.is_dir():
        raise PhantomCtrlError(f"output folder does not exist: {path.parent}")
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp")
    try:
        with open(tmp, "x", encoding="utf-8") as f:  # mode 0o666 & ~umask, like any file
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def comparison_page(
    panels: Sequence[Panel],
    b: int = 0,
    downsample: int = 1,
    force_scale: float | None = None,
    at_time: float | None = None,
    **kwargs: Any,
) -> str:
    """One page, the panels side by side: same camera, same force scale, time in sync.

    Args:
        panels: The runs to show (one or more).
        b: Which run of each log.
        downsample: Keep every ``downsample``-th log row.
        force_scale: Fixed arrow length per newton [m/N]; None: the largest |F| of all
            panels draws an arrow half the path extent long.
        at_time: Open paused at this log time [s] (the URL's ``#t=`` does the same).
        **kwargs: Passed to :func:`replay` (``robot_opacity``, ``play``).
    """
    from phantom_ctrl.viz.page import Pane, page_html
    from phantom_ctrl.viz.recorder import SceneRecorder

    if not panels:
        raise PhantomCtrlError("no run to show")
    view = frame_panels(panels, b, downsample, force_scale)
    panes = []
    for pn in panels:
        recorder = SceneRecorder()
        rep = replay(recorder.visualizer(), pn.log, pn.robot, pn.obstacle, b=b,
                     downsample=downsample, view=view, **kwargs)
        panes.append(Pane(recorder.encoded_commands(), pn.label, rep.t, rep.force_N,
                          view.force_scale))
    title = "phantom_ctrl: " + " | ".join(pn.label or pn.robot.name for pn in panels)
    return page_html(panes, title, at_time)


def write_comparison(panels: Sequence[Panel], path: str | Path, **kwargs: Any) -> Path:
    """Write :func:`comparison_page` atomically to ``path``; returns the path."""
    return _write_atomic(Path(path), comparison_page(panels, **kwargs))


def write_html(
    log: RunLog,
    robot: RobotModel,
    path: str | Path,
    obstacle: Obstacles = None,
    **kwargs: Any,
) -> Path:
    """Write a self-contained HTML animation of one run (opens without a server).

    The file is written atomically (a temporary file in the same directory, then renamed),
    so a failure never leaves a partial file.

    Args:
        log: The log (see :func:`replay`).
        robot: The robot that produced it.
        path: Output HTML file.
        obstacle: Virtual fixture(s) or region(s) to draw, or None.
        **kwargs: Passed to :func:`comparison_page` (``b``, ``downsample``, ``force_scale``,
            ``at_time``, ``label``, ...).

    Returns:
        The path written.
    """
    return _write_atomic(Path(path), html_page(log, robot, obstacle, **kwargs))


def html_page(log: RunLog, robot: RobotModel, obstacle: Obstacles = None, **kwargs: Any) -> str:
    """The self-contained HTML animation of one run, as a string (see :func:`write_html`).

    The page has the overlay of :mod:`phantom_ctrl.viz.page`: label (``label=``, default the
    robot's name), time, |F_contact|, the force scale and the colour legend.
    """
    label = kwargs.pop("label", robot.name)
    return comparison_page([Panel(label, log, robot, obstacle)], **kwargs)


def notebook_view(
    log: RunLog, robot: RobotModel, obstacle: Obstacles = None, height: int = 480, **kwargs: Any
) -> Any:
    """An IPython display object embedding the animation (an iframe with ``srcdoc``)."""
    import html

    from IPython.display import HTML

    page = html.escape(html_page(log, robot, obstacle, **kwargs), quote=True)
    return HTML(f'<iframe srcdoc="{page}" style="width:100%;height:{height}px;border:0">'
                "</iframe>")


def show(
    log: RunLog,
    robot: RobotModel,
    obstacle: Obstacles = None,
    server: Any = None,
    **kwargs: Any,
) -> str:
    """Replay one run in a live Meshcat server on 127.0.0.1 and return the viewer's URL.

    Args:
        log: The log (see :func:`replay`).
        robot: The robot that produced it.
        obstacle: Virtual fixture(s) or region(s) to draw, or None.
        server: A :class:`~phantom_ctrl.viz.server.MeshcatServer` to draw into; default a
            new persistent one, which keeps serving until the interpreter exits.
        **kwargs: Passed to :func:`replay`.

    Returns:
        The URL to open in a browser (``http://127.0.0.1:<port>/static/``).
    """
    from phantom_ctrl.viz.server import MeshcatServer

    server = MeshcatServer(persistent=True) if server is None else server
    server.visualizer.delete()
    replay(server.visualizer, log, robot, obstacle, **kwargs)
    return str(server.web_url)
